"""`python -m app` runs the gaitstudio command."""

import sys

from app.cli import main

sys.exit(main())
