# gaitstudio: two commands on a fresh clone.
#   make studio  — set up .venv (only if missing or stale) and launch the studio on 127.0.0.1:8080
#                  (open the URL it prints: http://127.0.0.1:8080/?token=…)
#   make test    — the same set-up (plus Chromium for the browser tests) and the whole suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
HOST ?= 127.0.0.1
PORT ?= 8080

.PHONY: setup cluster studio test lint format bench bench-compare browser models clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

setup: $(STAMP)

# The optional Ray backend (`.[cluster]`, ~250 MB) for its test against a real local cluster; if it
# cannot be installed, that test is reported as skipped with the reason.
CLUSTER_STAMP := $(VENV)/.installed-cluster
$(CLUSTER_STAMP): $(STAMP)
	@$(BIN)/python -m pip install --quiet -e '.[dev,cluster]' && touch $(CLUSTER_STAMP) \
	  || echo "warning: could not install the Ray extra: its test will be skipped"

cluster: $(CLUSTER_STAMP)

# Debian's chromium for the browser tests (playwright's own download does not work here).
browser:
	@if [ -x /usr/bin/chromium ]; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo "installing Debian's chromium for the browser tests"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	else echo "warning: /usr/bin/chromium missing and not root on Debian: browser tests will be skipped"; fi

studio: setup
	$(BIN)/gaitstudio serve --host $(HOST) --port $(PORT) --demo

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/pyright --pythonpath $(BIN)/python

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

# Two pytest workers, one test file each at a time (module fixtures such as a studio server are
# built once per file): browser tests wait on Chromium and servers while the other worker simulates.
TEST_WORKERS ?= 2
test: setup cluster browser lint
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

bench: setup
	$(BIN)/python -m tests.bench

# Same-run ratios against an older commit: make bench-compare BASE=<rev> BENCH="dynamics studio"
BASE ?= HEAD~1
BENCH ?= dynamics studio
ROUNDS ?= 3
bench-compare: setup
	$(BIN)/python -m tests.bench.compare --base $(BASE) --rounds $(ROUNDS) $(BENCH)

models: setup
	$(BIN)/gaitstudio models generate

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
