"""``psdtrace-device-sim PLANT.toml``: the reference device (the C device library around the C++
plant) on a new pty, whose path is the first output line (like ``psdtrace emulate --pty``)."""

from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from psdtrace import _core


class _Parser(argparse.ArgumentParser):
    """One-line usage errors, exit status 2 (as ``psdtrace``'s parser)."""

    def error(self, message: str):  # type: ignore[override]
        from psdtrace.errors import UsageError

        raise UsageError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="psdtrace-device-sim",
        description="Serve the simulated plant of PLANT.toml through the C device library (cpp/device) on a pty; "
                    "the first output line is the pty path.")
    parser.add_argument("config", metavar="PLANT.toml", help="run configuration (the plant, contour and start)")
    parser.add_argument("--lockstep", action="store_true",
                        help="start each control period when the host's command arrives, not on the clock "
                             "(reproducible runs, equal to psdtrace emulate --lockstep)")
    parser.add_argument("--watchdog-periods", type=int, metavar="K",
                        help="stop the motors after K control periods without a command (default: "
                             f"{_core.SerialOptions().watchdog_periods}, the default [serial] watchdog_periods)")
    parser.add_argument("--force-limit", type=float, metavar="N",
                        help="device force hard limit [N] (default: 90%% of the sensor range)")
    parser.add_argument("--report", action="store_true", help="print the device's counters on stderr at the end")
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    from psdtrace.errors import PsdtraceError, UsageError

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        from psdtrace.hardware import device_sim
        from psdtrace.hardware.sim_plant import SimulatedPlant

        plant = SimulatedPlant(args.config)
        options = device_sim.device_options(plant, watchdog_periods=args.watchdog_periods,
                                            force_limit=plant.force_limit_adc(args.force_limit),
                                            lockstep=args.lockstep)
        report = device_sim.serve_pty(plant, options)
    except KeyboardInterrupt:
        return 130
    except UsageError as error:
        print(error, file=sys.stderr)
        return 2
    except (PsdtraceError, ValueError, OSError) as error:
        print(f"psdtrace-device-sim: error: {error}", file=sys.stderr)
        return 2
    except RuntimeError as error:  # the plant could not go on (e.g. encoder counts beyond int32)
        print(f"psdtrace-device-sim: error: {error}", file=sys.stderr)
        return 1
    if args.report:
        names = ("periods", "plant_steps", "commands_received", "rejected_commands", "watchdog_stops",
                 "force_limit_stops", "host_stops", "telemetry_dropped", "tx_overflows", "overruns")
        print(" ".join(f"{name}={getattr(report, name)}" for name in names), file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
