"""``psdtrace calibrate``: fit the PSD camera's calibration map to points, or run a procedure."""

from __future__ import annotations

import argparse
import math
import sys


def register(commands) -> None:
    calibrate = commands.add_parser("calibrate", help="fit the PSD camera calibration map to u,v,y,z points")
    calibrate.add_argument("points", metavar="POINTS.csv", nargs="?",
                           help="calibration points, header u,v,y,z [m] (optional weight); with --port: ROBOT.toml")
    calibrate.add_argument("--simulate", metavar="CONFIG.toml",
                           help="instead: run a simulated procedure on this config's plant (see --procedure)")
    calibrate.add_argument("--procedure", choices=["board", "arm"],
                           help="with --simulate: the LED board (default) or the arm carrying its LED")
    calibrate.add_argument("--port", metavar="DEV",
                           help="instead: the arm-carried procedure on a device over this serial port "
                                "(ROBOT.toml as the positional argument)")
    calibrate.add_argument("--grid", metavar="NY,NZ", help="arm procedure: fitted points across y and z (default 7,5)")
    calibrate.add_argument("--settle", metavar="S", help="arm procedure: rest at each point before averaging [s] (default 0.3)")
    calibrate.add_argument("--average", metavar="S", help="arm procedure: PSD averaging window per point [s] (default 0.5)")
    calibrate.add_argument("--approach-distance", metavar="RAD",
                           help="arm procedure: each joint's final approach starts this far back; more than the "
                                "largest gap [rad] (default 0.2)")
    calibrate.add_argument("--field", metavar="Y0:Y1,Z0:Z1",
                           help="--port: the box of LED positions the camera sees, e.g. -60mm:60mm,-30mm:50mm "
                                "(default: the [limits] box; points the camera does not see are left out)")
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

    if args.port is not None or args.simulate is not None:
        procedure = "arm" if args.port is not None or args.procedure == "arm" else "board"
        for name in ("holdout_fraction", "seed"):  # the procedures hold out points of their own
            if getattr(args, name) is not None:
                raise ValueError(f"--{name.replace('_', '-')} is an option of the fit to POINTS.csv; the {procedure} "
                                 "procedure holds out points of its own")
    if args.port is not None:
        return _run_device(args)
    if (args.points is None) == (args.simulate is None):
        raise ValueError("calibrate takes either POINTS.csv or --simulate CONFIG.toml")
    inputs = (args.points, args.simulate)
    safe_write.check_output(args.output, inputs, "calibration map")
    if args.procedure is not None and args.simulate is None:
        raise ValueError("--procedure needs --simulate CONFIG.toml")
    if args.field is not None:
        raise ValueError("--field is an option of the procedure on a device (--port)")
    for name in ("grid", "settle", "average", "approach_distance"):
        if getattr(args, name) is not None and args.procedure != "arm":
            raise ValueError(f"--{name} is an option of the arm procedure (--port, or --simulate with --procedure arm)")
    if args.simulate is not None and args.procedure == "arm":
        return _run_simulated(args)
    if args.simulate is not None:
        from psdtrace import calibration_procedure, config

        result, points = calibration_procedure.board(
            config.load(args.simulate).plant, loss=args.loss or "huber", loss_scale=args.loss_scale,
            prune=not args.no_prune)
        result.procedure = "board"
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
    result.procedure = "points"
    result.save(args.output, inputs=inputs)
    print(calibration.format_report(result))
    print(f"wrote {args.output}")
    return 0


# ---------------------------------------------------------------------------------------------
# the arm-carried procedure (psdtrace.arm_procedure)


def _ap():
    from psdtrace import arm_procedure

    return arm_procedure


def parse_field(text):
    """``--field Y0:Y1,Z0:Z1`` (lengths, a bare number is metres) as (y0, y1, z0, z1) [m]."""
    from psdtrace.units import parse_length

    if text is None:
        return None
    parts = [part.split(":") for part in str(text).split(",")]
    if len(parts) != 2 or any(len(part) != 2 for part in parts):
        raise ValueError(f"--field must be Y0:Y1,Z0:Z1, e.g. --field -60mm:60mm,-30mm:50mm (got {text!r})")
    values = [parse_length(value.strip(), name="--field", minimum=-math.inf) for part in parts for value in part]
    if not (values[1] > values[0] and values[3] > values[2]):
        raise ValueError(f"--field must have Y0 < Y1 and Z0 < Z1 (got {text!r})")
    return tuple(values)


def _seconds(text, option: str):
    if text is None:
        return None
    value = str(text).strip()
    scale = 1.0
    for suffix, factor in (("ms", 1e-3), ("s", 1.0)):
        if value.endswith(suffix):
            value, scale = value[: -len(suffix)], factor
            break
    try:
        number = float(value) * scale
    except ValueError:
        raise ValueError(f"{option} must be a duration in seconds, e.g. 0.5 or 500ms (got {text!r})") from None
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{option} must be > 0 s (got {text!r})")
    return number


def procedure_options(args):
    values = {}
    if getattr(args, "grid", None) is not None:
        parts = str(args.grid).split(",")
        try:
            ny, nz = (int(x) for x in parts)
        except ValueError:
            raise ValueError(f"--grid must be NY,NZ, two integers >= 3 (got {args.grid!r})") from None
        values["grid"] = (ny, nz)
    for name in ("settle", "average"):
        value = _seconds(getattr(args, name, None), f"--{name}")
        if value is not None:
            values[name] = value
    if getattr(args, "approach_distance", None) is not None:
        try:
            distance = float(args.approach_distance)
        except ValueError:
            raise ValueError(f"--approach-distance must be a number of radians (got {args.approach_distance!r})") from None
        if not (math.isfinite(distance) and 0 < distance < 1.0):
            raise ValueError(f"--approach-distance must be in (0, 1) rad (got {args.approach_distance!r})")
        values["approach_distance"] = distance
    return _ap().ArmProcedureOptions(**values)


def _progress(done: int, total: int) -> None:
    if sys.stderr.isatty():
        print(f"\rcalibration point {done}/{total}", end="" if done < total else "\n", file=sys.stderr, flush=True)


def _print(calibration, points, output) -> None:
    from psdtrace.calibration import format_report

    print(format_report(calibration))
    print(_ap().summary_line(calibration, points))
    preflight = calibration.report.get("preflight")
    if preflight:
        from psdtrace.hardware.preflight import PreflightResult

        print(PreflightResult.from_meta(preflight).summary())
    print(f"wrote {output}")


def _run_simulated(args) -> int:
    """The procedure in process against the config's simulated plant (the host knows the
    config's nominal values; the truth is only used for the comparison lines)."""
    from psdtrace import config

    from psdtrace import safe_write

    safe_write.check_output(args.output, (args.simulate,), "calibration map")
    cfg = config.load(args.simulate)
    options = procedure_options(args)
    calibration, points, host = _ap().simulate(cfg, options=options, loss=args.loss or "huber",
                                                      loss_scale=args.loss_scale, prune=not args.no_prune,
                                                      progress=_progress)
    calibration.save(args.output, inputs=(args.simulate,))
    _print(calibration, points, args.output)
    error = _ap().map_error_against(cfg.plant.camera, calibration, host.plan.box)
    truth = {name: d.deadband_plus - d.deadband_minus for name, d in zip(_ap().JOINTS, (cfg.plant.pan, cfg.plant.tilt))}
    gaps = calibration.gaps or {}
    print(f"simulation truth: map error over the calibrated field RMS {1e3 * error['rms']:.4f} mm, max "
          f"{1e3 * error['max']:.4f} mm; gap widths "
          + ", ".join(f"{name} {gaps.get(name, float('nan')):.5f} rad (true {truth[name]:.5f})" for name in truth))
    return 0


def _run_device(args) -> int:
    """The procedure on a device over a serial port (the emulator included)."""
    from psdtrace.hardware.experiment import check_info, session_options
    from psdtrace.hardware.link import SerialLink
    from psdtrace.hardware.protocol import StopReason
    from psdtrace.hardware.session import run_session
    from psdtrace.robot_description import load_host_description

    if args.points is None:
        raise ValueError("calibrate --port DEV needs ROBOT.toml (the robot description)")
    if args.simulate is not None:
        raise ValueError("calibrate takes --port or --simulate, not both")
    if getattr(args, "procedure", None) == "board":
        raise ValueError("--procedure board needs --simulate: on a device the arm carries its LED")
    from psdtrace import safe_write

    safe_write.check_output(args.output, (args.points,), "calibration map")  # before anything moves
    # what the host knows: a ROBOT.toml, or the nominal description a simulation config implies
    robot = load_host_description(args.points)
    field = parse_field(args.field)
    if robot.kind == "simulation" and field is None:
        nominal = _ap().nominal_from_config(robot.simulation)  # its nominal camera gives the field
    else:
        nominal = _ap().nominal_from_robot(robot, field=field)
    options = procedure_options(args)
    host = _ap().ArmCalibrationHost(nominal, options, progress=_progress)

    def on_info(info):
        check_info(info, nominal.robot, args.port)
        host.on_info(info)

    link = SerialLink(args.port, baudrate=int(nominal.robot.serial.baud_rate))
    try:
        result = run_session(link, host, session_options(nominal.robot), on_info=on_info)
    finally:
        link.close()
    if host.error is not None:
        raise ValueError(f"calibration stopped (motors stopped{', confirmed' if result.stop_confirmed else ''}): "
                         f"{host.error}")
    if result.reason == StopReason.USER_INTERRUPT:
        print("psdtrace: calibration interrupted; motors stopped, nothing written", file=sys.stderr)
        return 130
    if host.sequence is None or not host.sequence.done:
        print(f"psdtrace: calibration stopped before the last point: {result.reason.name.lower()}: {result.detail}; "
              "nothing written", file=sys.stderr)
        return 3
    calibration, points = host.fit(loss=args.loss or "huber", loss_scale=args.loss_scale, prune=not args.no_prune)
    info = result.info
    assert info is not None and calibration.report is not None  # the sequence ran, so the Info came; a fit reports
    calibration.report["device"] = {"port": args.port, "device_id": info.device_id,
                                    "firmware_version": info.firmware_version,
                                    "stop_confirmed": bool(result.stop_confirmed)}
    calibration.save(args.output, inputs=(args.points,))
    _print(calibration, points, args.output)
    return 0
