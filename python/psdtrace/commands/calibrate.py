"""``psdtrace calibrate``: fit the PSD camera's calibration map to points, or run a procedure."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    calibrate = commands.add_parser("calibrate", help="fit the PSD camera calibration map to u,v,y,z points")
    calibrate.add_argument("points", metavar="POINTS.csv", nargs="?",
                           help="calibration points, header u,v,y,z [m] (optional weight)")
    calibrate.add_argument("--simulate", metavar="CONFIG.toml",
                           help="instead: run the simulated board procedure on this config's camera")
    calibrate.add_argument("--output", required=True, metavar="FILE", help="calibration map to write (JSON)")
    calibrate.add_argument("--loss", help="linear, huber or cauchy (default: huber)")
    from psdtrace.commands import length_type

    calibrate.add_argument("--loss-scale", type=length_type("--loss-scale", 0.05, allow_zero=False), metavar="S",
                           help="robust loss scale, e.g. 0.5mm (scipy's f_scale; a bare number is metres)")
    calibrate.add_argument("--no-prune", action="store_true", help="keep every term (no held-out pruning)")
    calibrate.add_argument("--holdout-fraction", type=float, metavar="F", help="share of points held out for pruning")
    calibrate.add_argument("--seed", type=int, help="seed of the held-out split")
    calibrate.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """``psdtrace calibrate POINTS.csv --output cal.json``: fit, save, print the report.
    ``psdtrace calibrate --simulate CONFIG.toml --output cal.json``: the simulated procedure."""
    from psdtrace import calibration, safe_write

    if (args.points is None) == (args.simulate is None):
        raise ValueError("calibrate takes either POINTS.csv or --simulate CONFIG.toml")
    inputs = (args.points, args.simulate)
    safe_write.check_output(args.output, inputs, "calibration map")
    if args.simulate is not None:
        from psdtrace import calibration_procedure, config

        result, points = calibration_procedure.board(
            config.load(args.simulate).plant, loss=args.loss or "huber", loss_scale=args.loss_scale,
            prune=not args.no_prune)
        result.save(args.output, inputs=inputs)
        print(calibration.format_report(result))
        print(calibration_procedure.summary_line(result, points))
        print(f"wrote {args.output}")
        return 0
    uv, yz, weights = calibration.read_points_csv(args.points)
    options = {}
    if args.holdout_fraction is not None:
        options["holdout_fraction"] = args.holdout_fraction
    if args.seed is not None:
        options["seed"] = args.seed
    result = calibration.fit(uv, yz, weights, loss=args.loss, loss_scale=args.loss_scale, prune=not args.no_prune,
                             **options)
    result.save(args.output, inputs=inputs)
    print(calibration.format_report(result))
    print(f"wrote {args.output}")
    return 0
