#!/usr/bin/env python3
"""Print the configuration reference tables: every key, its default and the `//!` comment of its
C++ field (unit and meaning). Run after changing an options struct:
    .venv/bin/python tools/config_table.py --write   (rewrites docs/reference/configuration.md's tables)"""

import pathlib
import re
import sys

from psdtrace import config

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIELD = re.compile(r"^\s*[\w:<>, ]+?\s+(\w+)(?:\{.*\}|\s*=\s*[^;]+)?;\s*(?://!<?\s*(.*))?$")


def comments() -> dict:
    found = {}
    for header in (ROOT / "cpp" / "include").rglob("*.hpp"):
        above = []  # //! lines just before a field document it when it has none of its own
        struct = None
        for line in header.read_text().splitlines():
            stripped = line.strip()
            opened = re.match(r"^struct (\w+)", stripped)
            if opened:
                struct = opened.group(1)
            if stripped.startswith("//!"):
                above.append(stripped[3:].strip())
                continue
            match = FIELD.match(line)
            if match:
                note = (match.group(2) or " ".join(above)).strip()
                if note:
                    found.setdefault((struct, match.group(1)), note)
            above = []
    return found


#: section -> the C++ struct whose field comments document its keys (config.SECTION_TABLE)
STRUCTS = {"robot": "PlantOptions", **{section.name: section.struct for section in config.SECTION_TABLE}}


def table() -> str:
    found = comments()
    notes = {}
    for key, (_, _, meaning) in config.RUN_KEYS.items():
        struct = config._run_struct(key)  # a forwarded key: its struct field's comment
        notes[("run", key)] = found.get((struct.__name__, key), meaning) if struct is not None else meaning
    notes[("contour", "tool_radius")] = "radius of the tool disc [m] (robot.contact.tool_radius; the old name tip_radius is still read)"
    for (struct, key), note in found.items():
        for section, name in STRUCTS.items():
            if name == struct:
                notes[(section, key)] = note
    section, out = None, []
    for name, key, value in config.defaults_table("paper"):
        if name != section:
            section = name
            out.append(f"\n**[{name}]**\n\n| key | default (paper) | unit, meaning |\n|---|---|---|")
        shown = config._toml_value(value)
        out.append(f"| `{key}` | `{shown}` | {notes.get((name, key), '').replace('|', '/')} |")
    return "\n".join(out) + "\n"


def main() -> None:
    if "--write" not in sys.argv:
        print(table())
        return
    readme = ROOT / "docs" / "reference" / "configuration.md"
    text = readme.read_text()
    begin = text.index("<!-- config-table:begin")
    begin = text.index("\n", begin) + 1
    end = text.index("<!-- config-table:end -->")
    readme.write_text(text[:begin] + table() + "\n" + text[end:])


if __name__ == "__main__":
    main()
