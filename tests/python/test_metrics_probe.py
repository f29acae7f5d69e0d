"""What a disc probe can touch (C++ ``probe_reachable``) against an independent reference: the
morphological opening of the region above the contour by shapely (``buffer(-r).buffer(r)``),
on seeded random contours; hand-computed corners; trimming and orientation of the metrics."""

import math

import numpy as np
import pytest
import shapely

from psdtrace import _core, metrics


def _rows(points):
    return np.ascontiguousarray(points, dtype=np.float64)


def random_contour(rng, count=14, span=0.1, height=0.02, steps=True):
    """A random graph-like polyline towards +y, sometimes with vertical steps, flat
    extensions of ``pad`` at both ends added by the caller."""
    y = np.sort(rng.uniform(0.0, span, size=count))
    z = rng.uniform(-height, height, size=count)
    points = np.column_stack([y, z])
    if steps:  # a vertical step: two points with the same y
        k = int(rng.integers(1, count - 1))
        points = np.insert(points, k + 1, [points[k, 0], points[k, 1] + rng.uniform(-height, height)], axis=0)
    return points


def padded(points, pad):
    """Flat runs of length ``pad`` before and after (so the ends of the opening are far away)."""
    first, last = points[0], points[-1]
    return _rows(np.vstack([[first[0] - pad, first[1]], points, [last[0] + pad, last[1]]]))


def shapely_opening(contour, r, quad_segs=128):
    """The region above the contour opened by a disc of radius r (shapely, independent)."""
    top = contour[:, 1].max() + 20 * r
    ring = np.vstack([contour, [[contour[-1, 0], top], [contour[0, 0], top]]])
    region = shapely.Polygon(ring)
    assert region.is_valid
    return region.buffer(-r, quad_segs=quad_segs).buffer(r, quad_segs=quad_segs)


def boundary_points(opened, y0, y1, z_max, spacing):
    line = shapely.segmentize(opened.exterior, spacing)
    points = np.asarray(line.coords)
    keep = (points[:, 0] > y0) & (points[:, 0] < y1) & (points[:, 1] < z_max)
    return points[keep]


def distances_to(points, curve):
    line = shapely.LineString(curve)
    return np.array([line.distance(shapely.Point(p)) for p in points])


@pytest.mark.parametrize("seed", range(8))
def test_reachable_curve_equals_the_shapely_opening(seed):
    rng = np.random.default_rng(seed)
    r = float(rng.uniform(0.002, 0.008))
    core = random_contour(rng, steps=seed % 2 == 0)
    contour = padded(core, 4 * r)
    reach = _core.probe_reachable(contour, r)
    curve = np.asarray(reach.curve)
    opened = shapely_opening(contour, r)
    y0, y1 = core[0, 0], core[-1, 0]
    top = contour[:, 1].max() + 5 * r
    reference = boundary_points(opened, y0, y1, top, r / 20)
    mine = curve[(curve[:, 0] > y0) & (curve[:, 0] < y1)]
    tolerance = 2e-3 * r
    assert distances_to(mine, np.asarray(opened.exterior.coords)).max() < tolerance
    assert distances_to(reference, curve).max() < tolerance
    # The curve never goes below the contour's material: every point is in the free region.
    region = shapely.Polygon(np.vstack([contour, [[contour[-1, 0], top + 20 * r], [contour[0, 0], top + 20 * r]]]))
    assert all(region.buffer(1e-9).covers(shapely.Point(p)) for p in curve)


@pytest.mark.parametrize("seed", range(8))
def test_unreachable_stretches_are_where_the_opening_leaves_the_contour(seed):
    rng = np.random.default_rng(100 + seed)
    r = float(rng.uniform(0.002, 0.008))
    contour = padded(random_contour(rng), 4 * r)
    reach = _core.probe_reachable(contour, r)
    opened = shapely_opening(contour, r)
    line = shapely.LineString(contour)
    pad = 4 * r  # the padded ends: there the reference region has corners of its own
    lengths = np.linspace(pad, line.length - pad, 1500)
    gap = np.array([opened.distance(line.interpolate(s)) for s in lengths])
    stretches = [(u.start, u.end) for u in reach.unreachable]
    inside = np.array([any(a <= s <= b for a, b in stretches) for s in lengths])
    assert np.all(inside[gap > 2e-3 * r]), "a point the probe cannot reach is outside every stretch"
    assert np.all(gap[~inside] < 2e-3 * r), "a listed-as-reachable point is away from the opening"
    for stretch in reach.unreachable:
        assert stretch.length == pytest.approx(stretch.end - stretch.start)
        start = line.interpolate(stretch.start)
        end = line.interpolate(stretch.end)
        assert (stretch.start_y, stretch.start_z) == pytest.approx((start.x, start.y), abs=1e-9)
        assert (stretch.end_y, stretch.end_z) == pytest.approx((end.x, end.y), abs=1e-9)
        # depth = the largest gap between the contour and the opening inside the stretch
        vertices = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(contour, axis=0), axis=1))])
        inner = vertices[(vertices > stretch.start) & (vertices < stretch.end)]
        dense = np.concatenate([np.linspace(stretch.start, stretch.end, 500), inner])
        deepest = max(opened.distance(line.interpolate(s)) for s in dense)
        assert stretch.depth == pytest.approx(deepest, abs=3e-3 * r)


@pytest.mark.parametrize("side", ["below", "above"])
def test_right_angle_corner_is_a_quarter_circle_fillet(side):
    r = 0.005
    sign = 1.0 if side == "below" else -1.0
    # a floor then a wall rising (free space above); mirrored for material above
    contour = _rows([[-0.05, 0.0], [0.0, 0.0], [0.0, sign * 0.05]])
    options = _core.ProbeReachOptions()
    options.material_side = getattr(_core.MaterialSide, side)
    reach = _core.probe_reachable(contour, r, options)
    (stretch,) = reach.unreachable
    assert stretch.start == pytest.approx(0.05 - r, abs=1e-9)
    assert stretch.end == pytest.approx(0.05 + r, abs=1e-9)
    assert stretch.length == pytest.approx(2 * r, abs=1e-9)
    assert stretch.depth == pytest.approx(r * (math.sqrt(2) - 1), rel=1e-3)
    curve = np.asarray(reach.curve)
    fillet = curve[(curve[:, 0] > -r + 1e-9) & (np.abs(curve[:, 1]) < r - 1e-9) & (curve[:, 0] < -1e-9)]
    assert len(fillet) > 40  # one point per degree
    centre = np.array([-r, sign * r])
    assert np.linalg.norm(fillet - centre, axis=1) == pytest.approx(r, abs=1e-9)


def test_convex_corner_and_zero_radius_keep_the_contour():
    convex = _rows([[-0.05, 0.0], [0.0, 0.0], [0.0, -0.05]])  # a step down: nothing to fillet
    reach = _core.probe_reachable(convex, 0.005)
    assert len(reach.unreachable) == 0
    assert shapely.LineString(np.asarray(reach.curve)).hausdorff_distance(shapely.LineString(convex)) < 1e-12
    wavy = _rows(np.column_stack([np.linspace(0, 0.1, 50), 0.01 * np.sin(np.linspace(0, 6, 50))]))
    sharp = _core.probe_reachable(wavy, 0.0)
    assert np.array_equal(np.asarray(sharp.curve), wavy) and len(sharp.unreachable) == 0


def test_a_gentle_curve_is_reachable_a_sharp_valley_is_not():
    y = np.linspace(-0.05, 0.05, 2001)
    broad = _rows(np.column_stack([y, 0.5 * y**2 / 0.02]))   # curvature radius 20 mm at the bottom
    assert len(_core.probe_reachable(broad, 0.005).unreachable) == 0
    narrow = _rows(np.column_stack([y, 0.5 * y**2 / 0.002]))  # 2 mm: a 5 mm disc cannot reach the bottom
    (stretch,) = _core.probe_reachable(narrow, 0.005).unreachable
    assert stretch.start_y < 0.0 < stretch.end_y
    assert stretch.depth > 1e-3


def test_bad_inputs_name_the_field():
    good = _rows([[0.0, 0.0], [0.1, 0.0]])
    with pytest.raises(ValueError, match="probe_radius"):
        _core.probe_reachable(good, -0.001)
    with pytest.raises(ValueError, match="probe_radius"):
        _core.probe_reachable(good, math.nan)
    with pytest.raises(ValueError, match="contour"):
        _core.probe_reachable(_rows([[0.0, 0.0]]), 0.001)
    with pytest.raises(ValueError, match="contour"):
        _core.probe_reachable(_rows([[0.0, 0.0], [math.nan, 1.0]]), 0.001)
    # a V far narrower than the disc, no flat anywhere: the probe touches only the two rims
    with pytest.raises(ValueError, match="probe_radius"):
        _core.probe_reachable(_rows([[0.0, 0.0], [0.0005, -0.05], [0.001, 0.0]]), 0.5)


# ---- metrics: orientation, trimming, the probe's truth ---------------------------------------


def test_frechet_is_the_same_whichever_way_the_truth_runs():
    y = np.linspace(-0.1, 0.1, 801)
    truth = np.column_stack([y, 0.01 * np.sin(2 * np.pi * y / 0.08)])
    recovered = truth[::-1] + [0.0, 0.002]  # the tool went -y, the truth CSV runs +y
    forward = metrics.contour_metrics(recovered, truth)
    backward = metrics.contour_metrics(recovered[::-1].copy(), truth)
    assert forward["frechet"] == pytest.approx(backward["frechet"], rel=1e-12)
    assert forward["frechet"] < 0.0025  # not the 0.2 m of comparing opposite ends


def test_metrics_over_the_traced_span_only():
    y = np.linspace(-0.1, 0.1, 2001)
    truth = np.column_stack([y, np.zeros_like(y)])
    traced = truth[(y > -0.05) & (y < 0.05)]
    recovered = traced + [0.0, 0.002]
    whole = metrics.contour_metrics(recovered, truth)
    assert whole["hausdorff"] > 0.05  # the untraced truth counts
    trimmed = metrics.contour_metrics(recovered, truth, traced=traced)
    assert trimmed["hausdorff"] == pytest.approx(0.002, abs=1e-6)
    assert trimmed["frechet"] == pytest.approx(0.002, abs=2e-4)
    detail = metrics.contour_metrics(recovered, truth, traced=traced, detail=True)
    assert detail["span"]["start"] == pytest.approx(0.05, abs=2e-4)
    assert detail["span"]["end"] == pytest.approx(0.15, abs=2e-4)
    with pytest.raises(ValueError, match="traced"):
        metrics.contour_metrics(recovered, truth, traced=np.array([[0.0, 0.0]]))


def test_corner_angle_in_degrees_finds_sixty_degree_flanks():
    # a trapezoid bump with 60° flanks: turns of 60° at each of its four vertices
    h = 0.01
    run = h / math.tan(math.radians(60))
    truth = np.array([[-0.05, 0], [-0.01 - run, 0], [-0.01, h], [0.01, h], [0.01 + run, 0], [0.05, 0]])
    recovered = truth + [0.0, 0.001]
    default = metrics.contour_metrics(recovered, truth)
    assert math.isnan(default["corner_overshoot"])  # 60° is not above the 60° default
    found = metrics.contour_metrics(recovered, truth, corner_angle=45.0)
    assert found["corner_overshoot"] == pytest.approx(0.001, abs=1e-4)
    with pytest.raises(ValueError, match="corner_angle"):
        metrics.contour_metrics(recovered, truth, corner_angle=200.0)


def test_probe_radius_compares_with_the_reachable_truth():
    r = 0.005
    truth = np.array([[-0.05, 0.0], [0.0, 0.0], [0.0, 0.05]])
    reach = _core.probe_reachable(_rows(truth), r)
    recovered = np.asarray(reach.curve)  # a perfect probe trace
    sharp = metrics.contour_metrics(recovered, truth)
    assert sharp["max"] == pytest.approx(r * (1 - 1 / math.sqrt(2)), rel=1e-3)  # arc midpoint to the walls
    probed = metrics.contour_metrics(recovered, truth, probe_radius=r, detail=True)
    assert probed["max"] < 1e-9
    (stretch,) = probed["unreachable"]
    assert stretch["length"] == pytest.approx(2 * r, abs=1e-9)
    assert stretch["start_point"] == pytest.approx([-r, 0.0], abs=1e-9)
    assert stretch["end_point"] == pytest.approx([0.0, r], abs=1e-9)
