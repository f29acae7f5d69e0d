"""``psdtrace simulate CONFIG.toml --output run.h5 [--robot ROBOT.toml]``: an experiment on the
simulated plant; exit 0 when it reached the end of travel, 3 on every other end (a safety stop,
max_duration) with the reason on one line."""

from __future__ import annotations

import argparse
import os


def register(commands) -> None:
    sim = commands.add_parser("simulate", help="run an experiment on the simulated plant, record it (HDF5)")
    sim.add_argument("config", metavar="CONFIG.toml", help="run configuration (see the README)")
    sim.add_argument("--output", required=True, metavar="RUN.h5", help="recording to write")
    sim.add_argument("--robot", metavar="ROBOT.toml",
                     help="the host's robot description (default: the one the config implies); the plant stays the config's")
    from psdtrace.commands._live import add_live_arguments

    add_live_arguments(sim)
    sim.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import config as config_module
    from psdtrace import recording
    from psdtrace.recovery import following_mask
    import sys

    from psdtrace.simulate import EXIT_SAFETY_STOP, Progress, simulate

    from psdtrace import safe_write
    from psdtrace.commands._live import open_live

    inputs = (args.config, getattr(args, "robot", None))  # --robot is an input too: never written over
    safe_write.check_output(args.output, inputs, "recording")
    cfg = config_module.load(args.config)
    live = open_live(args, contour=cfg.contour_points)
    bar = Progress(f"simulate {os.path.basename(args.config)}")
    try:
        result = simulate(cfg, progress=bar, live=live, robot=getattr(args, "robot", None))
        if live is not None:  # every recovered path, at the end
            from psdtrace.viewer import recovered_paths

            live.lines(float(result["telemetry"]["time"][-1]),
                       {f"path/{name}": points for name, points in recovered_paths(result).items()})
    finally:
        bar.close()
        if live is not None:
            live.close()
    recording.save(args.output, result, inputs=inputs)
    attrs = result.attrs
    truth, follower = result["truth"], result["follower"]
    following = following_mask(follower["state"])
    contact_fraction = float(truth["in_contact"][following].mean()) if following.any() else 0.0
    print(f"simulated {attrs['simulated_seconds']:.2f} s in {attrs['wall_seconds']:.2f} s "
          f"({attrs['simulated_seconds'] / max(attrs['wall_seconds'], 1e-9):.0f}x real time); "
          f"end: {attrs['end_reason']}; in contact {100 * contact_fraction:.1f} % of the following time")
    print(f"wrote {args.output}")
    if attrs["end_reason"] != "end of travel":  # 0 only when the run reached its end
        print(f"psdtrace: stopped before the end of travel: {attrs['end_reason']}", file=sys.stderr)
        return EXIT_SAFETY_STOP
    return 0
