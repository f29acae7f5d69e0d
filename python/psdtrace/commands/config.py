"""``psdtrace config``: every config key at its default, a robot description (``--hardware``), or
a check of a simulation config or a robot description (``--check``)."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    cfg = commands.add_parser("config", help="print every config key at its default, a robot description, "
                                             "or check a config file")
    cfg.add_argument("--preset", default="paper", choices=["paper", "typical"], help="robot preset (default: %(default)s)")
    cfg.add_argument("--check", metavar="FILE.toml",
                     help="validate a simulation config or a robot description (told apart by their sections) instead")
    cfg.add_argument("--hardware", action="store_true",
                     help="print a robot description (ROBOT.toml for psdtrace run) instead, each key with unit and meaning")
    cfg.add_argument("--from", dest="from_config", metavar="SIM.toml",
                     help="with --hardware: the description a simulation config implies (nominal values only)")
    cfg.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import config, robot_description

    if args.check:
        kind = robot_description.check_file(args.check)
        print(f"{args.check}: ok ({kind})")
        return 0
    if args.hardware or args.from_config:
        if args.from_config:
            description = robot_description.robot_from_simulation(config.load(args.from_config))
        else:
            description = robot_description.preset(args.preset)
        print(description.to_toml(), end="")
        return 0
    print(config.defaults_toml(args.preset), end="")
    return 0
