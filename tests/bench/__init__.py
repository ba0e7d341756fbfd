"""Benchmarks run by `make bench` (never by `make test`): each bench_*.py module has a main()."""
