"""``psdtrace config``: a config to start from (the keys a user sets, every other value of the
preset as a comment), ``--full`` every value, ``--hardware [--from SIM.toml]`` a robot description
(docs/robot.md), or ``--check FILE``: a robot description is validated; a simulation config loads,
its contour covers ``start_y`` and lies within the arm's reach."""

from __future__ import annotations

import argparse
import sys


def register(commands) -> None:
    cfg = commands.add_parser("config", help="print a config to start from, every value (--full), or check a file")
    cfg.add_argument("--preset", choices=["paper", "typical"], help="robot preset (default: paper)")
    cfg.add_argument("--full", action="store_true",
                     help="print every key with its value pinned (then changing `preset =` alone changes nothing)")
    cfg.add_argument("--check", metavar="CONFIG.toml",
                     help="check a config file: it loads, its contour covers start_y and is within reach")
    cfg.add_argument("--hardware", action="store_true",
                     help="print a robot description (ROBOT.toml for psdtrace run) instead, each key with unit and meaning")
    cfg.add_argument("--from", dest="from_config", metavar="SIM.toml",
                     help="with --hardware: the description a simulation config implies (nominal values only)")
    cfg.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import config, robot_description

    # an option the chosen output does not use would be silently ignored: refused instead
    others = {"--preset": args.preset is not None, "--full": args.full, "--hardware": args.hardware,
              "--from": args.from_config is not None}
    unused = ([name for name, given in others.items() if given] if args.check else
              ["--full"] if args.full and (args.hardware or args.from_config) else
              ["--preset"] if args.preset is not None and args.from_config else [])
    if unused:
        what = ("--check FILE checks the file as it is" if args.check else
                "a robot description always lists every key" if unused == ["--full"] else
                "--from SIM.toml gives the robot its preset")
        raise ValueError(f"{unused[0]} does not apply here: {what}")
    if args.preset is None:
        args.preset = "paper"
    if args.check:
        if robot_description.check_file(args.check) == "robot description":
            print(f"{args.check}: ok (robot description)")
            return 0
        loaded = config.load(args.check)
        problems = config.check_reach(loaded)
        for problem in problems:
            print(f"psdtrace: error: {problem}", file=sys.stderr)
        if problems:
            return 2
        print(f"{args.check}: ok (simulation config; contour {loaded.contour_name}, covers start_y, within reach)")
        return 0
    if args.hardware or args.from_config:
        if args.from_config:
            description = robot_description.robot_from_simulation(config.load(args.from_config))
        else:
            description = robot_description.preset(args.preset)
        print(description.to_toml(), end="")
        return 0
    print((config.defaults_toml if args.full else config.user_toml)(args.preset), end="")
    return 0
