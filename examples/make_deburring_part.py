"""Writes examples/deburring_part.dxf (ezdxf), the example part of docs/deburring.md.

Millimetres ($INSUNITS = 4), side view: drawing x = robot y, drawing y = robot z. Layers:

* ``PROFILE``     the nominal profile (the target): a semicircular groove (ARC), a chamfer
                  (LINE), a top with a dome (LWPOLYLINE with a bulge arc), a 90 degree wall and a
                  free-form run-out (SPLINE);
* ``AS_MACHINED`` the part as it came off the machine (what the simulator's robot touches):
                  the same profile with a 0.8 mm burr on the top and 0.3 mm of stock left on the
                  run-out;
* ``FIXTURE``, ``NOTES``  a clamp outline and a text, which a reader must not mistake for the part.

Run ``python examples/make_deburring_part.py`` to regenerate it.
"""

from __future__ import annotations

import os

import ezdxf

HERE = os.path.dirname(os.path.abspath(__file__))


def profile(space, layer: str, burr: float = 0.0, stock: float = 0.0) -> None:
    attributes = {"layer": layer}
    space.add_line((-110, 0), (-90, 0), dxfattribs=attributes)
    space.add_arc((-80, 0), 10, 180, 360, dxfattribs=attributes)          # groove, r 10 mm
    space.add_line((-70, 0), (-60, 0), dxfattribs=attributes)
    space.add_line((-60, 0), (-40, 15), dxfattribs=attributes)            # chamfer, 37 degrees
    top = [(-40, 15, 0.0)]
    if burr > 0:  # a burr: a small sharp bump on the top
        top += [(-22, 15, 0.0), (-20, 15 + burr, 0.0), (-18, 15, 0.0)]
    top += [(0, 15, -0.3), (30, 15, 0.0), (40, 15, 0.0)]                  # dome: bulge -0.3 (4.5 mm high)
    space.add_lwpolyline(top, format="xyb", dxfattribs=attributes)
    space.add_line((40, 15), (40, 0), dxfattribs=attributes)              # 90 degree wall
    fit = [(40, 0), (60, -3 + stock), (80, 2 + stock), (110, 0)]
    space.add_spline(fit, dxfattribs=attributes)                          # run-out


def main(path: str = os.path.join(HERE, "deburring_part.dxf")) -> str:
    document = ezdxf.new("R2000", units=4)
    document.header["$INSUNITS"] = 4
    for name, colour in (("PROFILE", 7), ("AS_MACHINED", 1), ("FIXTURE", 8), ("NOTES", 3)):
        document.layers.add(name, color=colour)
    space = document.modelspace()
    profile(space, "PROFILE")
    profile(space, "AS_MACHINED", burr=0.8, stock=0.3)
    space.add_lwpolyline([(-120, -20), (120, -20), (120, -30), (-120, -30)], close=True, dxfattribs={"layer": "FIXTURE"})
    space.add_text("psdtrace example part, mm", dxfattribs={"layer": "NOTES", "height": 4}).set_placement((-100, 30))
    document.saveas(path)
    return path


if __name__ == "__main__":
    print(main())
