"""``psdtrace config``: every config key at its default, or a check of a config file."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    cfg = commands.add_parser("config", help="print every config key at its default, or check a config file")
    cfg.add_argument("--preset", default="paper", choices=["paper", "typical"], help="robot preset (default: %(default)s)")
    cfg.add_argument("--check", metavar="CONFIG.toml", help="validate a config file instead")
    cfg.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import config

    if args.check:
        config.load(args.check)
        print(f"{args.check}: ok")
        return 0
    print(config.defaults_toml(args.preset), end="")
    return 0
