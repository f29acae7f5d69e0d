"""``psdtrace simulate CONFIG.toml --output run.h5``: an experiment on the simulated plant."""

from __future__ import annotations

import argparse
import os


def register(commands) -> None:
    sim = commands.add_parser("simulate", help="run an experiment on the simulated plant, record it (HDF5)")
    sim.add_argument("config", metavar="CONFIG.toml", help="run configuration (see the README)")
    sim.add_argument("--output", required=True, metavar="RUN.h5", help="recording to write")
    sim.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import config as config_module
    from psdtrace import recording
    from psdtrace.recovery import following_mask
    from psdtrace.simulate import Progress, simulate

    from psdtrace import safe_write

    safe_write.check_output(args.output, (args.config,), "recording")
    cfg = config_module.load(args.config)
    bar = Progress(f"simulate {os.path.basename(args.config)}")
    try:
        result = simulate(cfg, progress=bar)
    finally:
        bar.close()
    recording.save(args.output, result, inputs=(args.config,))
    attrs = result.attrs
    truth, follower = result["truth"], result["follower"]
    following = following_mask(follower["state"])
    contact_fraction = float(truth["in_contact"][following].mean()) if following.any() else 0.0
    print(f"simulated {attrs['simulated_seconds']:.2f} s in {attrs['wall_seconds']:.2f} s "
          f"({attrs['simulated_seconds'] / max(attrs['wall_seconds'], 1e-9):.0f}x real time); "
          f"end: {attrs['end_reason']}; in contact {100 * contact_fraction:.1f} % of the following time")
    print(f"wrote {args.output}")
    return 0
