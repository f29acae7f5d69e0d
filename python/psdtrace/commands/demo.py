"""``psdtrace demo``: the paper's result on the embedded simulator (what ``make demo`` runs)."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    demo = commands.add_parser("demo", help="run the main job on the embedded simulator")
    demo.add_argument("--output", default="demo-output", help="output directory (default: %(default)s)")
    demo.add_argument("--seed", type=int, help="random seed (default: the example configs' [run] seed)")
    demo.add_argument("--fast", action="store_true", help="simulate the PSD at the chain's output rate (quicker)")
    demo.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import demo

    demo.run_experiments(args.output, seed=args.seed, fast=args.fast, log=lambda text: print(text, flush=True))
    return 0
