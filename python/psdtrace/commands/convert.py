"""``psdtrace convert RUN.psdlog --output run.h5``: a run's recording rebuilt from its raw log."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    convert = commands.add_parser("convert", help="rebuild a run's HDF5 recording from its raw log (.psdlog)")
    convert.add_argument("log", metavar="RUN.psdlog", help="raw log written by psdtrace run")
    convert.add_argument("--output", required=True, metavar="RUN.h5", help="recording to write")
    convert.add_argument("--config", metavar="CONFIG.toml", help="run configuration (default: the one saved beside the log)")
    convert.add_argument("--calibration", metavar="MAP.json", help="calibration map (default: the run's, if it had one)")
    convert.add_argument("--first-session", action="store_true",
                         help="a log whose sequence or time runs backwards (a second session appended): "
                              "convert the part before it")
    convert.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import recording as recording_module
    from psdtrace.commands.run import load_calibration
    import sys

    from psdtrace import safe_write
    from psdtrace.hardware.experiment import host_description, log_paths, replay

    inputs = (args.log, args.log + ".json", log_paths(args.log, args.log)["sent"], args.config, args.calibration)
    safe_write.check_output(args.output, inputs, "recording")
    cfg = host_description(args.config) if args.config is not None else None
    recording = replay(args.log, cfg, calibration=load_calibration(args.calibration),
                       backwards="first" if args.first_session else "refuse")
    recording_module.save(args.output, recording, inputs=inputs)
    attrs = recording.attrs
    if attrs.get("replay_note"):
        print(f"psdtrace: note: {args.log}: {attrs['replay_note']}", file=sys.stderr)
    if attrs.get("info_from_sidecar"):
        print(f"psdtrace: note: {args.log}: the Info frame is damaged; used the device Info saved in "
              f"{args.log}.json", file=sys.stderr)
    print(f"converted {attrs['log_frames']} frames into {len(recording['telemetry']['time'])} ticks; "
          f"{attrs['log_rejected']} rejected, {attrs['log_truncated_tail_bytes']} bytes of a truncated last frame skipped")
    print(f"wrote {args.output}")
    return 0
