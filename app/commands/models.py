"""`gaitstudio models`: list, show and regenerate the robot models."""

from __future__ import annotations

import argparse
import math

import mujoco
import numpy as np

from app.commands import help_of
from app.commands.models_import import register_import
from app.output import print_json, print_table
from app.robot_options import add_robot_options, robot_from_args
from engine.robot import Robot, load_robot, shipped_models
from engine.robot.generate import write_generated
from engine.robot.overrides import effective_options
from engine.robot.registry import MODELS_DIR, imported_models


def register(sub: argparse._SubParsersAction) -> None:
    """Add `models` and its actions to the command line."""
    p = sub.add_parser("models", help=help_of("models"))
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    lst = actions.add_parser("list", help="list the shipped and the imported robots")
    lst.add_argument("--json", action="store_true", help="print JSON")
    lst.set_defaults(func=cmd_list)
    show = actions.add_parser("show", help="joints, channels, limits, masses, mass and height")
    show.add_argument("name", help="variant name (e.g. khr1-21) or path to a description table")
    show.add_argument("--json", action="store_true", help="print JSON")
    add_robot_options(show)
    show.set_defaults(func=cmd_show)
    gen = actions.add_parser("generate", help="regenerate MJCF, URDF and meshes from the tables")
    gen.set_defaults(func=cmd_generate)
    register_import(actions)


def cmd_list(args: argparse.Namespace) -> int:
    """Print the shipped variants and the imported robots (source, joints, channel map)."""
    rows = []
    for origin, entries in (("shipped", shipped_models()), ("imported", imported_models())):
        for e in entries:
            r = load_robot(e.name)
            rows.append(
                {"name": e.name, "joints": r.n_joints, "table": str(e.table), "source": origin,
                 "board_formats": r.description.has_channel_map}
            )  # fmt: skip
    if args.json:
        print_json(rows)
    else:
        print_table(
            ["name", "joints", "source", "board formats", "table"],
            [[r["name"], r["joints"], r["source"], "yes" if r["board_formats"] else "no (no "
              "channel map)", r["table"]] for r in rows],
        )  # fmt: skip
    return 0


def model_summary(name: str | Robot) -> dict:
    """Everything `models show` prints, as a JSON-ready dict (SI units, degrees marked)."""
    robot = name if isinstance(name, Robot) else load_robot(name)
    desc = robot.description
    servo = desc.servo
    data = _home_data(robot)
    return {
        "name": robot.name,
        "model_id": robot.model_id,
        "model": robot.model_label,
        "identity_sha256": robot.identity_hash(),
        "table": str(robot.entry.table),
        "total_mass_kg": float(np.sum(robot.mj_model.body_mass)),
        "height_m": _standing_height(robot, data),
        "joints": [
            {
                "name": j.name,
                "channel": j.channel,
                "sign": j.sign,
                "offset_deg": j.offset_deg,
                "home_deg": j.home_deg,
                "home_servo_deg": j.home_servo_deg,
                "lower_deg": j.limits_deg[0],
                "upper_deg": j.limits_deg[1],
                "axis": list(j.axis),
                "parent": j.parent,
                "child": j.child,
            }
            for j in desc.joints
        ],
        "segments": [
            {"name": s.name, "mass_kg": s.mass, "com_m": list(s.com)} for s in desc.segments
        ],
        "servo": {
            "name": servo.name,
            **{
                k: {"value": p.value, "unit": p.unit, "assumed": p.assumed, "source": p.source}
                for k, p in servo.params.items()
            },
            "damping": {"value": servo.damping, "unit": "N·m·s/rad", "derived": True},
        },
        "options": effective_options(desc),
    }


def cmd_show(args: argparse.Namespace) -> int:
    """Print one variant's joint and segment tables."""
    if args.robot_file or args.set:
        robot = robot_from_args(argparse.Namespace(**{**vars(args), "robot_file": args.robot_file
                                or (args.name if args.name.endswith(".toml") else None)}),
                                None, default=args.name)  # fmt: skip
    else:
        robot = load_robot(args.name)
    s = model_summary(robot)
    if args.json:
        print_json(s)
        return 0
    print(f"{s['model_id']}  ({s['table']})")
    if s["model_id"] != s["name"]:
        print(f"model: {s['model']}")
    print(f"total mass {s['total_mass_kg']:.4f} kg, standing height {s['height_m']:.4f} m\n")
    print_table(
        ["joint", "ch", "sign", "offset°", "home°", "servo home°", "lower°", "upper°"],
        [
            [
                j["name"],
                j["channel"],
                j["sign"],
                j["offset_deg"],
                j["home_deg"],
                j["home_servo_deg"],
                j["lower_deg"],
                j["upper_deg"],
            ]
            for j in s["joints"]
        ],
    )
    print()
    print_table(["segment", "mass kg"], [[g["name"], g["mass_kg"]] for g in s["segments"]])
    print()
    print_table(
        ["servo parameter", "value", "unit", "assumed", "source"],
        [
            [k, v["value"], v["unit"], v.get("assumed", "derived"), v.get("source", "")]
            for k, v in s["servo"].items()
            if isinstance(v, dict)
        ],
    )
    print()
    print_table(
        ["model option", "value", "unit", "uncertainty", "source"],
        [
            [o["name"], o["value"], o["unit"], _span(o["uncertainty"]), o["source"]]
            for o in s["options"]
        ],
    )
    return 0


def _span(span: list | None) -> str:
    return "" if not span else f"[{span[0]:g}, {span[1]:g}]"


def cmd_generate(args: argparse.Namespace) -> int:
    """Regenerate every model's files (shipped and imported); report which changed."""
    changed = []
    for table in sorted(MODELS_DIR.glob("*/*.toml")) + [e.table for e in imported_models()]:
        changed += write_generated(table)
    print(f"{len(changed)} file(s) changed" + "".join(f"\n  {p}" for p in changed))
    return 0


def _home_data(robot):

    data = mujoco.MjData(robot.mj_model)
    mujoco.mj_resetDataKeyframe(robot.mj_model, data, robot.mj_model.key("home").id)
    mujoco.mj_forward(robot.mj_model, data)
    return data


def _standing_height(robot, data) -> float:
    """Highest point of any collision box above the floor in the home pose [m]."""

    m = robot.mj_model
    top = -math.inf
    for g in range(m.ngeom):
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
            continue
        corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3)
        pts = data.geom_xpos[g] + (corners * m.geom_size[g]) @ data.geom_xmat[g].reshape(3, 3).T
        top = max(top, float(pts[:, 2].max()))
    return top
