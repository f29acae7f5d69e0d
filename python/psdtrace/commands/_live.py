"""``--live [PORT]`` and ``--live-host`` for the commands that run the loop (simulate, run): a
read-only Foxglove WebSocket server (psdtrace.viewer.LiveView) publishing while the run goes on."""

from __future__ import annotations

import argparse
import sys

DEFAULT_PORT = 8765


def add_live_arguments(parser) -> None:
    group = parser.add_argument_group("live view (Foxglove WebSocket protocol, read-only)")
    group.add_argument("--live", nargs="?", type=int, const=DEFAULT_PORT, metavar="PORT",
                       help=f"serve the run's channels live on PORT (default {DEFAULT_PORT}; 0 picks a free port) "
                            "for Foxglove or Lichtblick: ws://HOST:PORT")
    group.add_argument("--live-host", default="127.0.0.1", metavar="HOST",
                       help="address the live view listens on (default %(default)s: this machine only)")
    group.add_argument("--live-rate", type=_rate, default=50.0, metavar="HZ",
                       help="messages per second per channel at most (default %(default)s)")


def _rate(text: str) -> float:
    """``--live-rate``: a finite number of messages per second > 0 (checked with or without --live)."""
    import math

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"--live-rate must be a finite number > 0 of messages per second (got {text!r})")
    return value


def open_live(args: argparse.Namespace, contour=None, calibration=None):
    """A started LiveView when ``--live`` was given, else None; prints where it listens."""
    if getattr(args, "live", None) is None:
        return None
    from psdtrace.viewer import LiveView

    if not 0 <= args.live <= 65535:
        raise ValueError(f"--live: a port in 0..65535 (got {args.live})")
    if not args.live_rate > 0:
        raise ValueError(f"--live-rate must be > 0 (got {args.live_rate:g})")
    live = LiveView(host=args.live_host, port=args.live, rate=args.live_rate, contour=contour, calibration=calibration)
    print(f"live view on {live.url} (Foxglove WebSocket, read-only)", file=sys.stderr, flush=True)
    return live
