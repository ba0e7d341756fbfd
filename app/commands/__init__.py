"""Subcommands of `gaitstudio`, one module each, and the one line of help each shows.

The table lets ``gaitstudio --help`` list every command, and a command register its options,
without importing the other commands' modules (MuJoCo and Pinocchio load only where used).
"""

# command name: (module under app.commands, the help line of `gaitstudio --help`)
COMMANDS: dict[str, tuple[str, str]] = {
    "enhance": ("enhance", "make a board program of a motion against the dynamic model"),
    "models": ("models", "robot models: list, show, generate, import"),
    "motion": ("motion", "generate, show or validate keyframe motions"),
    "library": ("library", "the motion library: list, add, rename, slots, export"),
    "export": ("export", "write a motion as HTH CSV, HTH3 .RCB or an RCB-1 upload stream"),
    "import": ("import_", "read an HTH CSV, HTH3 .RCB or RCB-1 upload stream into a native motion"),
    "upload": ("upload", "upload a motion into an RCB-1 motion slot over the serial cable"),
    "serve": ("serve", "run the browser studio"),
    "simulate": ("simulate", "simulate a motion in MuJoCo: χ, fall, final foot poses"),
    "jobs": ("jobs", "enhancer jobs: submit, list, show, watch, cancel, result"),
    "worker": ("worker", "run queued enhancer jobs (SIGTERM: hand jobs back, exit)"),
    "bench": ("bench", "run the benchmarks (results under results/)"),
    "calibrate": ("calibrate", "fit the robot model to measured trials: an overlay"),
}


def help_of(name: str) -> str:
    """The one-line help of command ``name``."""
    return COMMANDS[name][1]
