"""Subcommands of `gaitstudio`, one module each."""
