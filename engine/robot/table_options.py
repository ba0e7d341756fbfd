"""Parses the model options of a description table: servo extras, ``[floor]`` and ``[foot]``.

Every entry is ``{ value, unit, assumed, source, uncertainty = [lo, hi] }``; the value must lie
in the option's physical range (engine.robot.options) and so must the uncertainty span.
Options a table leaves out take the implicit defaults, which reproduce the model as it was.
"""

from __future__ import annotations

from typing import Any

from engine.robot.description import Param
from engine.robot.options import IMPLICIT, OPTIONS

IMPLICIT_SOURCE = "implicit default: the effect is off (the table does not set it)"


def parse_option(ctx: Any, p: dict, field: str, name: str, value_key: str = "value") -> Param:
    """One option entry ``p`` of the table as a Param, checked against its physical range."""
    opt = OPTIONS[name]
    if value_key not in p:
        ctx.fail(field + ".value", "missing")
    value = opt.check(p[value_key], f"{ctx.path}: {field}.value")
    unit = ctx.get(p, "unit", str, field + ".unit")
    if unit != opt.unit:
        ctx.fail(field + ".unit", f"expected {opt.unit!r}, got {unit!r}")
    span = None
    if "uncertainty" in p:
        span = ctx.vec(p, "uncertainty", 2, field + ".uncertainty")
        if opt.choices:
            ctx.fail(field + ".uncertainty", "a choice has no uncertainty span")
        for v in span:
            opt.check(v, f"{ctx.path}: {field}.uncertainty")
        if not span[0] <= value <= span[1]:
            ctx.fail(field + ".uncertainty", f"{list(span)} does not contain the value {value}")
    return Param(
        value=value,
        unit=unit,
        assumed=ctx.get(p, "assumed", bool, field + ".assumed"),
        source=ctx.get(p, "source", str, field + ".source"),
        uncertainty=span,
    )


def implicit(name: str) -> Param:
    """The implicit default of option ``name`` (the effect off)."""
    return Param(IMPLICIT[name], OPTIONS[name].unit, False, IMPLICIT_SOURCE)


def parse_servo_options(ctx: Any, body: dict, servo: str, required: tuple[str, ...]) -> dict:
    """Every servo option of the table ``servos.<servo>`` (the ``required`` ones must be there)."""
    out: dict[str, Param] = {}
    for name, opt in OPTIONS.items():
        if opt.group != "servo":
            continue
        field = f"servos.{servo}.{opt.key}"
        if opt.key not in body:
            if opt.key in required:
                ctx.fail(field, "missing")
            out[opt.key] = implicit(name)
            continue
        out[opt.key] = parse_option(ctx, ctx.get(body, opt.key, dict, field), field, name)
    return out


def parse_contact(ctx: Any, table: dict) -> tuple[dict[str, Param], dict[str, Param]]:
    """The ``[floor]`` and ``[foot]`` options (a table without ``[floor]`` gives its friction
    as ``simulation.floor_friction`` = [sliding, torsional, rolling])."""
    out: dict[str, dict[str, Param]] = {"floor": {}, "foot": {}}
    if "floor" not in table:
        mu = ctx.vec(table.get("simulation", {}), "floor_friction", 3, "simulation.floor_friction")
        for key, v in zip(("friction", "torsional_friction", "rolling_friction"), mu, strict=True):
            p = {"value": v, "unit": OPTIONS[f"floor.{key}"].unit, "assumed": True,
                 "source": "simulation.floor_friction"}  # fmt: skip
            out["floor"][key] = parse_option(ctx, p, "simulation.floor_friction", f"floor.{key}")
    for group in ("floor", "foot"):
        body = ctx.get(table, group, dict, group, {})
        known = sorted(o.key for o in OPTIONS.values() if o.group == group)
        for key in body:
            if key not in known:
                ctx.fail(f"{group}.{key}", f"unknown option; {group} options: {known}")
        for name, opt in OPTIONS.items():
            if opt.group != group or opt.key in out[group]:
                continue
            field = f"{group}.{opt.key}"
            if opt.key in body:
                p = ctx.get(body, opt.key, dict, field)
                out[group][opt.key] = parse_option(ctx, p, field, name)
            elif name in IMPLICIT:
                out[group][opt.key] = implicit(name)
            else:
                ctx.fail(field, "missing")
    return out["floor"], out["foot"]
