#!/usr/bin/env python3
"""docs/robot.md's key tables, from the bound C++ option structs (defaults: the paper preset's
description) and psdtrace.robot_description.MEANINGS (unit, meaning). Run after changing a struct:
    .venv/bin/python tools/robot_table.py --write   (rewrites the block in docs/robot.md)"""

import math
import pathlib
import sys

from psdtrace import robot_description as rd  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- robot-keys:begin -->", "<!-- robot-keys:end -->"


def _shown(value) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "(unknown: omit)"
    return rd._value(value).replace("|", "\\|")


def table() -> str:
    description = rd.preset("paper")
    defaults = {}
    for section, items in rd.sections(description):
        base = "joints.<name>" if section.startswith("joints.") else section
        for key, value in items:
            defaults.setdefault((base, key), [])
            defaults[(base, key)].append(_shown(value))
    planar = rd.RobotDescription(options=rd._core.ControllerOptions(), serial=rd._core.SerialOptions())
    planar.options.arm = rd._core.ArmType.planar_2r
    for key in rd.GEOMETRY_KEYS["planar_2r"]:
        defaults[("robot", key)] = [_shown(getattr(planar.options.planar_2r, key))]
    lines = ["| section | key | default | unit | meaning |", "|---|---|---|---|---|"]
    for section, key, unit, meaning in rd.key_table():
        values = defaults.get((section, key), [""])
        shown = values[0] if len(set(values)) == 1 else " / ".join(values)
        meaning = meaning.replace("|", "\\|")
        lines.append(f"| `[{section}]` | `{key}` | {shown} | {unit} | {meaning} |")
    lines += ["", "Keys this issue added to simulation configs (the plant's truth):", "",
              "| section | key | default | meaning |", "|---|---|---|---|",
              "| `[robot]` | `linear_x_lead` | 0.01 | linear x axis travel per revolution of its drive's output [m] |",
              "| `[robot.linear_x]` | (the DriveOptions keys of `[robot.pan]`) | preset | the linear x axis drive: gear, encoder, its own backlash |",
              "| `[limits]` | (the `[limits]` keys above) | as above | the host's soft limits in a simulated run |"]
    if len(defaults.get(("joints.<name>", "gear_ratio"), [])) > 1:
        lines.append("")
        lines.append("Joint defaults are given per joint in wire order (linear_x / pan / tilt).")
    return "\n".join(lines)


def main() -> None:
    text = table()
    if "--write" in sys.argv:
        path = ROOT / "docs" / "robot.md"
        doc = path.read_text()
        head, _, rest = doc.partition(BEGIN)
        _, _, tail = rest.partition(END)
        path.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
    else:
        print(text)


if __name__ == "__main__":
    main()
