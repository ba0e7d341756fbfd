"""The `gaitstudio` command."""
