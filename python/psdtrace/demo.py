"""``psdtrace demo``: the main job on the embedded simulator."""

from __future__ import annotations

import argparse


def run(args: argparse.Namespace) -> int:
    from psdtrace.psd import synthetic_demo

    return synthetic_demo(args)
