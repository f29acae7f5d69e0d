"""``psdtrace toolpath CONTOUR --cutter-radius R --side free|material --output path.gcode``: the
cutter-centre path at the cutter radius from the contour, as G-code in the YZ plane."""

from __future__ import annotations

import argparse
import math


def register(commands) -> None:
    from psdtrace import toolpath
    from psdtrace.commands._cad_options import add_cad_arguments, length, speed

    parser = commands.add_parser("toolpath", help="G-code of the cutter path along a contour (offset by its radius)")
    parser.add_argument("contour", metavar="CONTOUR", help="contour (CSV y,z in metres, or a DXF drawing)")
    from psdtrace.units import LIMITS

    parser.add_argument("--cutter-radius", required=True, type=length("--cutter-radius", maximum=LIMITS["tool_radius"]),
                        metavar="R",
                        help="cutter radius (3mm, 0.003; a bare number is metres; at most 50 mm)")
    parser.add_argument("--side", choices=toolpath.SIDES, default="free",
                        help="free: the cutter in free space beside the contour (deburring, default); material: inside")
    parser.add_argument("--material-side", choices=toolpath.MATERIAL_SIDES, default="below",
                        help="where the material is (as psdtrace compare): below (-z, default), right or left of "
                             "the contour in its point order")
    parser.add_argument("--output", required=True, metavar="PATH.gcode", help="G-code to write")
    parser.add_argument("--feed", type=speed("--feed"), default=toolpath.DEFAULT_FEED, metavar="F",
                        help=f"feed along the path (600mm/min, 10mm/s; bare: m/s; default "
                             f"{toolpath.DEFAULT_FEED * 60e3:g}mm/min)")
    parser.add_argument("--safe-height", type=length("--safe-height", positive=False, minimum=-math.inf), metavar="H",
                        help="z of the rapid moves (default: 10 mm above the path's highest point)")
    parser.add_argument("--passes", type=int, default=1, metavar="N",
                        help="passes, the last at the cutter radius, each earlier one --step farther out (default 1)")
    parser.add_argument("--step", type=length("--step", positive=False, maximum=LIMITS["tool_radius"]), default=0.0, metavar="S",
                        help="distance between passes (with --passes > 1)")
    parser.add_argument("--path-chord", type=length("--path-chord"), default=toolpath.DEFAULT_CHORD, metavar="LENGTH",
                        help=f"chord error of the rounded corners (default {toolpath.DEFAULT_CHORD * 1e3:g}mm)")
    parser.add_argument("--reach-tolerance", type=length("--reach-tolerance"), default=toolpath.DEFAULT_REACH_TOLERANCE,
                        metavar="LENGTH", help="report contour stretches farther than this from the cutter "
                                               f"(default {toolpath.DEFAULT_REACH_TOLERANCE * 1e3:g}mm)")
    add_cad_arguments(parser, "CONTOUR")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import toolpath
    from psdtrace.commands._cad_options import read_contour

    if not 1 <= args.passes <= toolpath.MAX_PASSES:
        raise ValueError(f"--passes must be in [1, {toolpath.MAX_PASSES}] (got {args.passes})")
    if args.passes > 1 and not args.step > 0:
        raise ValueError("--step must be > 0 with --passes > 1")
    if args.passes == 1 and args.step > 0:  # one pass has no step: it would be silently ignored
        raise ValueError("--step is the distance between passes: give --passes N > 1 with it")
    contour = read_contour(args.contour, args)
    try:
        path = toolpath.compute(contour, args.cutter_radius, side=args.side, material_side=args.material_side,
                                passes=args.passes, step=args.step, chord=args.path_chord,
                                reach_tolerance=args.reach_tolerance)
    except ValueError as error:
        raise ValueError(f"--cutter-radius/--step: {error}") from None
    toolpath.write_gcode(args.output, path, feed=args.feed, safe_height=args.safe_height, title=args.contour,
                         inputs=(args.contour,))
    mm = 1e3
    points = sum(len(piece) for tool_pass in path.passes for piece in tool_pass.pieces)
    print(f"{args.contour}: cutter radius {args.cutter_radius * mm:.3f} mm on the {args.side} side, "
          f"{len(path.passes)} pass(es), {points} points -> {args.output} (G21 G90 G19, feed {args.feed * 60e3:g} mm/min)")
    if path.unreachable:
        print(f"the cutter cannot reach {len(path.unreachable)} stretch(es) of the contour "
              f"(concave corners or grooves narrower than the cutter):")
        print(f"  {'from (y, z) [mm]':>22}  {'to (y, z) [mm]':>22}  {'deepest at (y, z) [mm]':>24}  {'left [mm]':>9}")
        for stretch in path.unreachable:
            a, b, c = stretch["start_point"], stretch["end_point"], stretch["deepest_point"]
            print(f"  ({a[0] * mm:9.3f}, {a[1] * mm:8.3f})  ({b[0] * mm:9.3f}, {b[1] * mm:8.3f})  "
                  f"  ({c[0] * mm:9.3f}, {c[1] * mm:8.3f})  {stretch['depth'] * mm:9.4f}")
    else:
        print("the cutter reaches every point of the contour")
    return 0
