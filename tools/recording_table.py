#!/usr/bin/env python3
"""Print (or --write into docs/reference/recording.md) the inventory of a recording generated
from the code: a short simulated run (fast PSD, raw frames kept, calibrated) saved and read back;
every root attribute, text dataset and group/dataset with its dtype and row shape.
    .venv/bin/python tools/recording_table.py --write"""

import os
import pathlib
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- recording-table:begin (tools/recording_table.py --write) -->", "<!-- recording-table:end -->"


def inventory() -> str:
    import h5py

    import psdtrace

    run = psdtrace.simulate({"run": {"psd_mode": "fast", "max_duration": 0.5, "record_raw_psd": True},
                             "contour": {"builtin": "step90"}})
    with tempfile.TemporaryDirectory() as directory:
        path = os.path.join(directory, "run.h5")
        psdtrace.save(path, run)
        lines = ["| dataset | dtype | per row |", "|---|---|---|"]
        with h5py.File(path, "r") as handle:
            attributes = sorted(handle.attrs)
            texts = sorted(name for name, item in handle.items() if isinstance(item, h5py.Dataset))
            for group in sorted(name for name, item in handle.items() if isinstance(item, h5py.Group)):
                for name in sorted(handle[group]):
                    data = handle[group][name]
                    shape = data.shape[1:]
                    lines.append(f"| `{group}/{name}` | {np.dtype(data.dtype).name} | "
                                 f"{'scalar' if not shape else ' × '.join(str(n) for n in shape)} |")
    head = [f"Root attributes: {', '.join(f'`{a}`' for a in attributes)}.", "",
            f"Text datasets: {', '.join(f'`{t}`' for t in texts)}.", ""]
    return "\n".join(head + lines) + "\n"


def main() -> None:
    table = inventory()
    if "--write" not in sys.argv:
        print(table)
        return
    page = ROOT / "docs" / "reference" / "recording.md"
    text = page.read_text()
    begin = text.index(BEGIN) + len(BEGIN) + 1
    end = text.index(END)
    page.write_text(text[:begin] + table + "\n" + text[end:])


if __name__ == "__main__":
    main()
