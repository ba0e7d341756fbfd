"""The model options a robot table, an overlay or ``--set`` may change, by dotted name.

Each option has a unit, a physical range (a value outside it is refused wherever it comes from)
and, in the table, a default value with its source and an uncertainty range (the span a real
robot's value is believed to lie in, used by the sensitivity table and by calibration).

Names: ``servo.KEY`` sets KEY for every servo, ``servo.JOINT.KEY`` for one joint's servo (a
per-joint value wins over the all-servo one whatever the order), ``floor.KEY`` and ``foot.KEY``
set the sole–floor contact. docs/robot-model.md explains every option.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from engine.errors import ModelError


@dataclass(frozen=True)
class OptionDef:
    """One option: unit, value kind, physical range [lo, hi] (or choices), whether per joint."""

    group: str
    key: str
    unit: str
    kind: type
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple[Any, ...] = ()
    per_joint: bool = False
    help: str = ""

    @property
    def bounds(self) -> tuple[float, float]:
        """(lo, hi) of a numeric option, ±inf where it has no bound."""
        return (-math.inf if self.lo is None else self.lo, math.inf if self.hi is None else self.hi)

    @property
    def name(self) -> str:
        """The dotted name, e.g. ``servo.kp``."""
        return f"{self.group}.{self.key}"

    def check(self, value: Any, where: str) -> Any:
        """``value`` converted to this option's kind; ModelError naming ``where`` if not valid."""
        if self.choices:
            if value not in self.choices:
                raise ModelError(f"{where}: {value!r} is not one of {list(self.choices)}")
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ModelError(f"{where}: expected a number [{self.unit}], got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise ModelError(f"{where}: not a finite number: {value!r}")
        lo, hi = self.bounds
        low_bad = v <= lo if self.lo_open else v < lo
        if low_bad or v > hi:
            bracket = "(" if self.lo_open else "["
            unit = f" {self.unit}" if self.unit not in ("", "1") else ""
            raise ModelError(
                f"{where}: {v:g}{unit} is outside the physical range "
                f"{bracket}{self.lo:g}, {self.hi:g}]{unit}"
            )
        return v


def _servo(key, unit, lo, hi, lo_open=False, help=""):
    return OptionDef("servo", key, unit, float, lo, hi, lo_open, (), True, help)


def _floor(key, unit, lo, hi, lo_open=False, help=""):
    return OptionDef("floor", key, unit, float, lo, hi, lo_open, (), False, help)


OPTIONS: dict[str, OptionDef] = {
    o.name: o
    for o in (
        _servo("no_load_speed", "rad/s", 0.0, 100.0, True, "speed at zero torque"),
        _servo("stall_torque", "N·m", 0.0, 20.0, True, "torque at zero speed (the force clamp)"),
        _servo("kp", "N·m/rad", 0.0, 1000.0, True, "P gain at the reference stretch"),
        _servo("armature", "kg·m²", 0.0, 0.01, False, "reflected rotor inertia"),
        _servo("frictionloss", "N·m", 0.0, 2.0, False, "gear (Coulomb) friction"),
        _servo("backlash_deg", "deg", 0.0, 10.0, False, "total free play of the output"),
        _servo("deadband_deg", "deg", 0.0, 5.0, False, "half-width of the zero-torque band"),
        _servo("stretch", "ICS", 1.0, 127.0, False, "ICS stretch; kp scales with it"),
        _servo("speed", "ICS", 1.0, 127.0, False, "ICS speed; drive voltage fraction speed/127"),
        _servo("punch", "N·m", 0.0, 2.0, False, "minimum torque outside the dead band"),
        _floor("friction", "1", 0.0, 3.0, True, "sliding friction coefficient (one μ)"),
        _floor("torsional_friction", "m", 0.0, 0.05, False, "torsional friction (condim ≥ 4)"),
        _floor("rolling_friction", "m", 0.0, 0.01, False, "rolling friction (condim 6)"),
        _floor("impratio", "1", 1.0, 100.0, False, "friction/normal impedance (stiction)"),
        OptionDef(
            "foot",
            "contact",
            "",
            str,
            choices=("box", "corners", "point"),
            help="sole contact: box, 4 corner points, or one (GJK) point per sole",
        ),
        OptionDef(
            "foot",
            "condim",
            "",
            int,
            choices=(3, 4, 6),
            help="contact dimensions: 3 sliding, 4 + torsional, 6 + rolling",
        ),
    )  # fmt: skip
}
GROUPS = ("servo", "floor", "foot")

# Defaults of the options a table may leave out (they reproduce the model as it was before the
# option existed, so older tables keep their exact behaviour).
IMPLICIT = {
    "servo.backlash_deg": 0.0,
    "servo.deadband_deg": 0.0,
    "servo.stretch": 60.0,
    "servo.speed": 127.0,
    "servo.punch": 0.0,
    "floor.impratio": 1.0,
    "foot.contact": "box",
    "foot.condim": 3,
}
STRETCH_REF = "stretch_ref"  # the servo table's reference stretch at which kp is given


@dataclass(frozen=True)
class Override:
    """One option value set over the table: full dotted name, value, its source and ±spread."""

    name: str
    value: Any
    source: str  # where it was set ("--set servo.kp=10", "FILE:LINE: servo.kp"): errors name it
    uncertainty: float | None = None
    origin: str = ""  # where the value came from (an overlay's source), shown beside it


def resolve_name(name: str, joints: tuple[str, ...] | list[str], where: str) -> tuple[str, str]:
    """(option name, joint or "") of dotted ``name``; ModelError naming ``where`` if unknown."""
    parts = name.split(".")
    joint = ""
    if len(parts) == 3 and parts[0] == "servo":
        joint = parts[1]
        if joint not in joints:
            raise ModelError(
                f"{where}: unknown joint {joint!r} in {name!r}; joints: {list(joints)}"
            )
        key = f"servo.{parts[2]}"
    else:
        key = name
    if key not in OPTIONS:
        raise ModelError(f"{where}: unknown model option {name!r}; options: {sorted(OPTIONS)}")
    return key, joint


def parse_assignment(text: str, where: str = "--set") -> tuple[str, Any]:
    """``NAME=VALUE`` → (NAME, number or word); ModelError if not of that form."""
    name, sep, raw = text.partition("=")
    name, raw = name.strip(), raw.strip()
    if not sep or not name or not raw:
        raise ModelError(f"{where} {text!r}: expected NAME=VALUE, e.g. servo.kp=10")
    try:
        value: Any = int(raw) if raw.lstrip("+-").isdigit() else float(raw)
    except ValueError:
        value = raw
    if name == "foot.condim" and isinstance(value, float) and value.is_integer():
        value = int(value)
    return name, value


def is_model_option(name: str) -> bool:
    """Whether a dotted ``--set`` name addresses the robot model (servo./floor./foot.)."""
    return name.split(".", 1)[0] in GROUPS
