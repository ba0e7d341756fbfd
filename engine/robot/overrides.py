"""What-if values over a robot table: ``--set NAME=VALUE`` and calibration overlays, applied.

``apply_overrides(desc, overrides)`` returns the description with every value replaced (each
checked against the option's physical range, its source recorded); ``effective_options(desc)``
lists every option's value and source, as ``models show`` prints them; ``identity_hash`` is the
model's identity (base variant + every value set over the table), which changes whenever an
override does, so anything made for another model can tell it is stale.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from engine.robot.description import Param, RobotDescription, ServoSpec
from engine.robot.options import OPTIONS, Override, parse_assignment, resolve_name


def overrides_from_sets(items: Sequence[str], where: str = "--set") -> tuple[Override, ...]:
    """``NAME=VALUE`` strings as overrides (names and values are checked when applied)."""
    out = []
    for text in items:
        name, value = parse_assignment(text, where)
        out.append(Override(name, value, f"{where} {name}={value}"))
    return tuple(out)


def apply_overrides(desc: RobotDescription, overrides: Sequence[Override]) -> RobotDescription:
    """``desc`` with ``overrides`` applied in order (a per-joint value wins over ``servo.*``)."""
    if not overrides:
        return desc
    servo = dict(desc.servo.params)
    floor, foot = dict(desc.floor), dict(desc.foot)
    joint_servo = {j: dict(v) for j, v in desc.joint_servo.items()}
    for ov in overrides:
        name, joint = resolve_name(ov.name, desc.joint_names, ov.source)
        opt = OPTIONS[name]
        value = opt.check(ov.value, ov.source)
        if opt.kind is int:
            value = int(value)
        span = None
        if ov.uncertainty is not None:
            s = float(ov.uncertainty)
            span = (value - s, value + s)
        shown = f"{ov.source} ({ov.origin})" if ov.origin else ov.source
        param = Param(value, opt.unit, False, shown, span)
        if opt.group == "servo":
            (joint_servo.setdefault(joint, {}) if joint else servo)[opt.key] = param
        else:
            {"floor": floor, "foot": foot}[opt.group][opt.key] = param
    return replace(
        desc,
        servo=ServoSpec(desc.servo.name, desc.servo.description, servo, desc.servo.stretch_ref),
        floor=floor,
        foot=foot,
        joint_servo=joint_servo,
        overrides=tuple(desc.overrides) + tuple(overrides),
    )


def effective_options(desc: RobotDescription) -> list[dict[str, Any]]:
    """Every option's effective value: name, value, unit, source, uncertainty, assumed."""
    rows = []
    for name, opt in OPTIONS.items():
        rows.append(_row(name, desc.option(name)))
        if opt.per_joint:
            for joint in desc.joint_names:
                own = desc.joint_servo.get(joint, {})
                if opt.key in own:
                    rows.append(_row(f"servo.{joint}.{opt.key}", own[opt.key]))
    return rows


def _row(name: str, p: Param) -> dict[str, Any]:
    return {
        "name": name,
        "value": p.value,
        "unit": p.unit,
        "source": p.source,
        "uncertainty": list(p.uncertainty) if p.uncertainty else None,
        "assumed": p.assumed,
    }


def identity_hash(base: str, overrides: Sequence[Override], overlay_sha256: str = "") -> str:
    """SHA-256 (hex) of the model's identity: base variant, overlay content, --set values."""
    doc = {
        "base": base,
        "overlay": overlay_sha256,
        "set": [[o.name, o.value] for o in overrides],
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
