"""Metrics against hand-computed cases and independent references written here (shapely's
Hausdorff, a NumPy discrete Fréchet table, brute-force point-to-segment distances)."""

import numpy as np
import pytest
import shapely

from psdtrace import metrics
from psdtrace.recovery import arc_length, resample


def brute_distances(points, curve):
    """Distance of each point to each segment, minimum over the segments, and the closest points."""
    a, b = curve[:-1], curve[1:]
    e = b - a
    length2 = np.einsum("ij,ij->i", e, e)
    w = points[:, None, :] - a[None, :, :]
    t = np.where(length2 > 0, np.einsum("pij,ij->pi", w, e) / np.where(length2 > 0, length2, 1), 0.0)
    t = np.clip(t, 0.0, 1.0)
    closest = a[None] + t[..., None] * e[None]
    d = np.linalg.norm(points[:, None, :] - closest, axis=2)
    k = np.argmin(d, axis=1)
    rows = np.arange(len(points))
    return d[rows, k], closest[rows, k]


def numpy_frechet(a, b):
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    ca = np.empty_like(d)
    ca[0] = np.maximum.accumulate(d[0])
    ca[:, 0] = np.maximum.accumulate(d[:, 0])
    for i in range(1, len(a)):
        for j in range(1, len(b)):
            ca[i, j] = max(min(ca[i - 1, j], ca[i - 1, j - 1], ca[i, j - 1]), d[i, j])
    return ca[-1, -1]


def random_walk(rng, count, step=0.01):
    return np.cumsum(rng.normal(0.0, step, size=(count, 2)), axis=0)


def wavy(y, amplitude=0.01, period=0.08, phase=0.0):
    return np.column_stack([y, amplitude * np.sin(2 * np.pi * y / period + phase)])


def test_shifted_line_offset_and_rms_equal_the_shift():
    truth = np.array([[-0.1, 0.0], [0.1, 0.0]])
    recovered = np.column_stack([np.linspace(-0.1, 0.1, 401), np.full(401, -0.002)])
    values = metrics.contour_metrics(recovered, truth)
    assert values["rms"] == pytest.approx(0.002, abs=1e-15)
    assert values["max"] == pytest.approx(0.002, abs=1e-15)
    assert values["mean_offset_z"] == pytest.approx(-0.002, abs=1e-15)
    assert values["mean_offset_y"] == pytest.approx(0.0, abs=1e-15)
    assert values["hausdorff"] == pytest.approx(0.002, abs=1e-15)
    assert values["frechet"] == pytest.approx(0.002, abs=1e-15)
    assert np.isnan(values["corner_overshoot"])
    assert set(values) == set(metrics.METRIC_KEYS)


def test_offset_along_a_sloped_line_is_perpendicular():
    # Truth z = y (45°), recovered shifted by +d in y: closest-point offset is (d/2, -d/2).
    truth = np.array([[-0.1, -0.1], [0.1, 0.1]])
    y = np.linspace(-0.05, 0.05, 101)
    shift = 0.004
    recovered = np.column_stack([y + shift, y])
    values = metrics.contour_metrics(recovered, truth)
    assert values["mean_offset_y"] == pytest.approx(shift / 2, rel=1e-12)
    assert values["mean_offset_z"] == pytest.approx(-shift / 2, rel=1e-12)
    assert values["rms"] == pytest.approx(shift / np.sqrt(2), rel=1e-12)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_closest_points_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    curve = random_walk(rng, int(rng.integers(2, 300)))
    curve = np.insert(curve, len(curve) // 2, curve[len(curve) // 2], axis=0)  # a zero-length segment
    points = rng.uniform(curve.min(axis=0) - 0.1, curve.max(axis=0) + 0.1, size=(2000, 2))
    points[:10] *= 1000.0  # far outside the grid
    distance, closest = metrics.closest_points(points, curve)
    reference, _ = brute_distances(points, curve)
    np.testing.assert_allclose(distance, reference, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(points - closest, axis=1), distance, rtol=1e-9, atol=1e-15)


def test_large_problem_matches_brute_force_on_a_sample():
    rng = np.random.default_rng(8)
    truth = wavy(np.linspace(-0.1, 0.1, 10_001))
    recovered = wavy(rng.uniform(-0.1, 0.1, 100_000)) + rng.normal(0.0, 0.001, size=(100_000, 2))
    distance, _ = metrics.closest_points(recovered, truth)
    sample = rng.choice(len(recovered), 300, replace=False)
    reference, _ = brute_distances(recovered[sample], truth)
    np.testing.assert_allclose(distance[sample], reference, rtol=1e-12, atol=1e-15)
    values = metrics.contour_metrics(recovered[np.argsort(recovered[:, 0])], truth, frechet_spacing=0.01)
    assert values["rms"] == pytest.approx(np.sqrt(np.mean(distance**2)), rel=1e-12)
    assert values["max"] == pytest.approx(distance.max(), rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("densify", [None, 0.5, 0.1])
def test_hausdorff_matches_shapely(seed, densify):
    rng = np.random.default_rng(seed)
    a = random_walk(rng, int(rng.integers(2, 80)))
    b = random_walk(rng, int(rng.integers(2, 80))) + rng.normal(0, 0.02, 2)
    expected = shapely.hausdorff_distance(shapely.LineString(a), shapely.LineString(b), densify=densify)
    got = metrics.hausdorff_distance(a, b, densify=densify or 0.0)
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-15)
    truth_metrics = metrics.contour_metrics(a, b, hausdorff_densify=densify or 0.0)
    assert truth_metrics["hausdorff"] == pytest.approx(expected, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("seed", range(8))
def test_discrete_frechet_matches_numpy_table(seed):
    rng = np.random.default_rng(100 + seed)
    a = random_walk(rng, int(rng.integers(1, 60)))
    b = random_walk(rng, int(rng.integers(1, 60)))
    expected = numpy_frechet(a, b)
    assert metrics.discrete_frechet_distance(a, b) == pytest.approx(expected, rel=1e-14, abs=1e-16)
    assert metrics.discrete_frechet_distance(b, a) == pytest.approx(expected, rel=1e-14, abs=1e-16)


@pytest.mark.parametrize("seed", range(4))
def test_discrete_frechet_of_a_noisy_path_along_its_curve_matches_numpy_table(seed):
    # a long noisy path against the curve it follows (a recovered contour against its truth):
    # the C++ search takes the table's band near its diagonal; the value must be the table's (to
    # the last bits a native build's fused multiply-adds may change)
    rng = np.random.default_rng(200 + seed)
    s = np.linspace(0.0, 1.0, 1500)
    path = np.column_stack([0.26 * s, 0.01 * np.sin(25 * s)]) + rng.normal(0, 10.0 ** -(seed + 2), (1500, 2))
    t = np.linspace(0.0, 1.0, 80)
    truth = np.column_stack([0.26 * t, 0.01 * np.sin(25 * t)])
    expected = numpy_frechet(path, truth)
    assert metrics.discrete_frechet_distance(path, truth) == pytest.approx(expected, rel=1e-14)
    backwards = numpy_frechet(truth, path[::-1])  # far apart: the whole table
    assert metrics.discrete_frechet_distance(truth, path[::-1]) == pytest.approx(backwards, rel=1e-14)


def test_frechet_after_resampling_and_its_bounds():
    rng = np.random.default_rng(12)
    truth = wavy(np.linspace(-0.1, 0.1, 301))
    recovered = wavy(np.sort(rng.uniform(-0.1, 0.1, 500)), phase=0.2) + np.array([0.001, 0.0005])
    spacing = 0.002
    expected = numpy_frechet(resample(recovered, spacing=spacing), resample(truth, spacing=spacing))
    assert metrics.frechet_distance(recovered, truth, spacing) == pytest.approx(expected, rel=1e-14)
    values = metrics.contour_metrics(recovered, truth, frechet_spacing=spacing)
    assert values["frechet"] == pytest.approx(expected, rel=1e-14)
    # Fréchet is never below Hausdorff of the same point sets (up to the resampling).
    assert values["frechet"] >= metrics.hausdorff_distance(resample(recovered, spacing=spacing), truth) - 1e-12


@pytest.mark.parametrize("seed", [3, 4])
def test_resample_matches_numpy_interpolation(seed):
    rng = np.random.default_rng(seed)
    points = random_walk(rng, 40)
    points[7] = points[6]  # a repeated point
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    np.testing.assert_allclose(arc_length(points), s, rtol=1e-14)
    out = resample(points, count=333)
    stations = np.linspace(0.0, s[-1], 333)
    expected = np.column_stack([np.interp(stations, s, points[:, 0]), np.interp(stations, s, points[:, 1])])
    np.testing.assert_allclose(out, expected, atol=1e-14)
    spaced = resample(points, spacing=0.003)
    assert len(spaced) == int(np.ceil(s[-1] / 0.003)) + 1
    np.testing.assert_array_equal(spaced[[0, -1]], points[[0, -1]])


def test_corners_of_a_step_and_none_on_a_smooth_curve():
    step = np.array([[0.1, 0.0], [0.0, 0.0], [0.0, -0.02], [-0.1, -0.02]])
    np.testing.assert_array_equal(metrics.find_corners(step), [1, 2])
    assert len(metrics.find_corners(wavy(np.linspace(-0.1, 0.1, 2001)))) == 0
    # A 50° turn is not a corner at the default 60°, but is at 45°.
    bend = np.array([[0.0, 0.0], [1.0, 0.0], [1.0 + np.cos(np.radians(50)), np.sin(np.radians(50))]])
    assert len(metrics.find_corners(bend)) == 0
    np.testing.assert_array_equal(metrics.find_corners(bend, corner_angle=45.0), [1])


def test_corner_overshoot_is_the_largest_excursion_near_a_corner():
    step = np.array([[0.1, 0.0], [0.0, 0.0], [0.0, -0.02], [-0.1, -0.02]])
    path = resample(step, spacing=1e-4)
    # Overshoot past the top corner: a 3 mm triangular excursion in -y around z = -1 mm, and a
    # 1 mm bump far from any corner (outside the 5 mm windows).
    bump = np.abs(path[:, 1] + 0.001) < 0.001
    path[bump, 0] -= 0.003 * (1 - np.abs(path[bump, 1] + 0.001) / 0.001)
    far = np.abs(path[:, 0] - 0.05) < 0.002
    path[far, 1] += 0.001
    values = metrics.contour_metrics(path, step)
    distance, _ = metrics.closest_points(path, step)
    assert values["corner_overshoot"] == pytest.approx(0.003, rel=1e-9)
    assert values["max"] == pytest.approx(distance.max())


def brute_normal_deviation(recovered, point, normal, max_distance):
    a, e = recovered[:-1], np.diff(recovered, axis=0)
    out = np.full(len(point), np.nan)
    for k, (q, n) in enumerate(zip(point, normal)):
        den = n[0] * e[:, 1] - n[1] * e[:, 0]
        ok = np.abs(den) > 0
        w = a - q
        lam = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / np.where(ok, den, 1)
        u = (w[:, 0] * n[1] - w[:, 1] * n[0]) / np.where(ok, den, 1)
        hit = ok & (u >= -1e-12) & (u <= 1 + 1e-12) & (np.abs(lam) <= max_distance)
        if hit.any():
            lam = lam[hit]
            out[k] = lam[np.argmin(np.abs(lam) - 1e-15 * np.sign(lam))]
    return out


def test_deviation_matches_brute_force_normal_intersections():
    rng = np.random.default_rng(21)
    target = wavy(np.linspace(0.1, -0.1, 401))  # the paper's direction, -y
    recovered = wavy(np.linspace(-0.11, 0.11, 3001), phase=0.15) + rng.normal(0, 2e-4, (3001, 2))
    result = metrics.deviation_along_target(recovered, target, station_spacing=5e-4, max_normal_distance=0.01)
    expected = brute_normal_deviation(recovered, result["point"], result["normal"], 0.01)
    np.testing.assert_array_equal(np.isnan(result["deviation"]), np.isnan(expected))
    ok = np.isfinite(expected)
    assert ok.mean() > 0.95
    np.testing.assert_allclose(result["deviation"][ok], expected[ok], atol=1e-12)
    # Normals: unit, perpendicular to the target, pointing up (free space above, material below).
    np.testing.assert_allclose(np.linalg.norm(result["normal"], axis=1), 1.0, rtol=1e-12)
    assert np.all(result["normal"][:, 1] > 0)


def test_deviation_on_a_step_matches_brute_force():
    # Vertical and horizontal normals, the bisectors at the two corners, repeated target points.
    rng = np.random.default_rng(22)
    target = np.array([[0.1, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, -0.02], [-0.1, -0.02]])
    recovered = resample(target, spacing=2e-4) + rng.normal(0, 1e-4, (1101, 2))
    result = metrics.deviation_along_target(recovered, target, station_spacing=2.5e-4, max_normal_distance=0.005)
    expected = brute_normal_deviation(recovered, result["point"], result["normal"], 0.005)
    np.testing.assert_array_equal(np.isnan(result["deviation"]), np.isnan(expected))
    ok = np.isfinite(expected)
    np.testing.assert_allclose(result["deviation"][ok], expected[ok], atol=1e-12)
    corner = np.argmin(np.abs(result["station"] - 0.1))
    np.testing.assert_allclose(result["normal"][corner], [-np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)
    wall = np.abs(result["station"] - 0.11) < 0.009
    np.testing.assert_allclose(result["normal"][wall], np.tile([-1.0, 0.0], (wall.sum(), 1)), atol=1e-12)


def bump_contour(center=0.02, width=0.01, height=0.001):
    y = np.linspace(-0.1, 0.1, 4001)
    offset = np.abs(y - center) < width / 2
    z = np.where(offset, height * 0.5 * (1 + np.cos(2 * np.pi * (y - center) / width)), 0.0)
    return np.column_stack([y, z])


@pytest.mark.parametrize("direction", [1, -1])
def test_compare_finds_the_bump_that_was_put_there(direction):
    target = np.array([[-0.1, 0.0], [0.1, 0.0]])[::direction]
    recovered = bump_contour()[::direction]
    result = metrics.deviation_along_target(recovered, target, tolerance=5e-4)
    assert len(result["intervals"]) == 1
    interval = result["intervals"][0]
    center = 0.12 if direction == 1 else 0.08  # arc length along the target in its own order
    assert interval["kind"] == "material_left"
    assert interval["peak"] == pytest.approx(0.001, abs=1e-6)
    assert interval["peak_station"] == pytest.approx(center, abs=1e-4)
    assert interval["start"] == pytest.approx(center - 0.0025, abs=2e-5)
    assert interval["end"] == pytest.approx(center + 0.0025, abs=2e-5)
    # A dent is material removed: negative.
    dented = recovered * np.array([1.0, -1.0])
    removed = metrics.deviation_along_target(dented, target, tolerance=5e-4)["intervals"]
    assert len(removed) == 1 and removed[0]["kind"] == "removed"
    assert removed[0]["peak"] == pytest.approx(-0.001, abs=1e-6)


def test_material_side_flips_the_sign():
    target = np.array([[-0.1, 0.0], [0.1, 0.0]])
    recovered = bump_contour()
    right = metrics.deviation_along_target(recovered, target, material_side="right")
    left = metrics.deviation_along_target(recovered, target, material_side="left")
    np.testing.assert_allclose(right["deviation"], -left["deviation"], atol=1e-15)
    assert right["intervals"][0]["kind"] == "material_left"
    assert left["intervals"][0]["kind"] == "removed"


def test_uncovered_stations_are_nan_and_break_intervals():
    target = np.array([[-0.1, 0.0], [0.1, 0.0]])
    recovered = np.array([[-0.05, 0.001], [0.05, 0.001]])
    result = metrics.deviation_along_target(recovered, target, tolerance=5e-4)
    covered = np.isfinite(result["deviation"])
    np.testing.assert_array_equal(covered, np.abs(result["point"][:, 0]) <= 0.05 + 1e-12)
    assert len(result["intervals"]) == 1
    assert result["intervals"][0]["start"] == pytest.approx(0.05, abs=1e-4)
    assert result["intervals"][0]["end"] == pytest.approx(0.15, abs=1e-4)


def test_deviation_intervals_interpolate_the_crossings():
    station = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    deviation = np.array([0.0, 2.0, 3.0, 0.0, -2.0, np.nan, -3.0])
    intervals = metrics.deviation_intervals(station, deviation, 1.0)
    assert [i["kind"] for i in intervals] == ["material_left", "removed", "removed"]
    assert intervals[0]["start"] == pytest.approx(0.5) and intervals[0]["end"] == pytest.approx(2 + 2 / 3)
    assert intervals[0]["peak"] == 3.0 and intervals[0]["peak_station"] == 2.0
    assert intervals[1]["start"] == pytest.approx(3.5) and intervals[1]["end"] == 4.0  # NaN next: no interpolation
    assert intervals[2]["start"] == 6.0 and intervals[2]["end"] == 6.0


def test_merge_gap_joins_chattering_runs():
    station = np.arange(8.0)
    deviation = np.array([0.0, 2.0, 0.5, 2.0, 0.0, 0.0, 0.0, 2.0])
    assert len(metrics.deviation_intervals(station, deviation, 1.0)) == 3
    merged = metrics.deviation_intervals(station, deviation, 1.0, merge_gap=1.5)
    assert len(merged) == 2
    assert merged[0]["start"] == pytest.approx(0.5) and merged[0]["end"] == pytest.approx(3.5)
    assert len(metrics.deviation_intervals(station, deviation, 1.0, merge_gap=10.0)) == 1
    with pytest.raises(ValueError, match="merge_gap must be >= 0"):
        metrics.deviation_intervals(station, deviation, 1.0, merge_gap=-1.0)


LINE = np.array([[0.0, 0.0], [1.0, 0.0]])


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: metrics.contour_metrics(LINE[:1], LINE), "recovered must have at least 2 points"),
        (lambda: metrics.contour_metrics(LINE, LINE[:1]), "truth must have at least 2 points"),
        (lambda: metrics.contour_metrics(np.array([[0.0, np.nan], [1, 0]]), LINE), "recovered must be finite"),
        (lambda: metrics.contour_metrics(LINE, np.array([[0.0, 0], [0, 0]])), "truth must have a positive length"),
        (lambda: metrics.contour_metrics(np.ones((3, 3)), LINE), r"recovered must have shape \(N, 2\)"),
        (lambda: metrics.contour_metrics(LINE, np.ones(4)), r"truth must have shape \(N, 2\)"),
        (lambda: metrics.contour_metrics(LINE, LINE, frechet_spacing=0.0), "frechet_spacing must be > 0"),
        (lambda: metrics.contour_metrics(LINE, LINE, corner_window=-1.0), "corner_window must be > 0"),
        (lambda: metrics.contour_metrics(LINE, LINE, corner_angle=200.0), "corner_angle must be in"),
        (lambda: metrics.contour_metrics(LINE, LINE, hausdorff_densify=2.0), "hausdorff_densify must be"),
        (lambda: metrics.contour_metrics(LINE, LINE, frechet_spacing=1e-9), "frechet_spacing must be large enough"),
        (lambda: metrics.contour_metrics(LINE, LINE, spacing=1.0), "unknown key metrics.spacing"),
        (lambda: metrics.deviation_along_target(LINE, LINE, tolerance=0.0), "tolerance must be > 0"),
        (lambda: metrics.deviation_along_target(LINE, LINE, tolerance=-1e-3), "tolerance must be > 0"),
        (lambda: metrics.deviation_along_target(LINE, LINE, station_spacing=0.0), "station_spacing must be > 0"),
        (lambda: metrics.deviation_along_target(LINE, LINE[:1]), "target must have at least 2 points"),
        (lambda: metrics.deviation_along_target(LINE, LINE, material_side="sideways"), "material_side must be one of"),
        (lambda: metrics.deviation_intervals([0, 1], [0.0], 1.0), "same length"),
        (lambda: metrics.deviation_intervals([0, 1], [0.0, 1.0], 0.0), "tolerance must be > 0"),
        (lambda: metrics.hausdorff_distance(LINE, LINE[:1]), "b must have at least 2 points"),
        (lambda: metrics.frechet_distance(LINE, LINE, 0.0), "spacing must be > 0"),
        (lambda: resample(LINE[:1], count=5), "points must have at least 2 points"),
        (lambda: resample(LINE, count=1), "count must be >= 2"),
        (lambda: resample(LINE), "exactly one of spacing or count"),
    ],
)
def test_bad_inputs_raise_value_error_naming_the_field(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_truth_comparison_reuses_the_index():
    truth = wavy(np.linspace(-0.1, 0.1, 501))
    comparison = metrics.truth_comparison(truth, corner_window=0.002)
    assert comparison.options.corner_window == 0.002
    shifted = truth + np.array([0.0, 0.001])
    first = metrics.as_dict(comparison.evaluate(shifted))
    again = metrics.contour_metrics(shifted, truth, corner_window=0.002)
    assert metrics.json_ready(first) == metrics.json_ready(again)
    assert 0.0 < first["mean_offset_z"] <= 0.001  # the perpendicular offset's z part


def test_long_calls_release_the_gil():
    import threading

    rng = np.random.default_rng(5)
    a = np.cumsum(rng.normal(0, 1e-3, (12_000, 2)), axis=0)
    b = np.cumsum(rng.normal(0, 1e-3, (12_000, 2)), axis=0)
    count = 0
    running = True

    def spin():
        nonlocal count
        while running:
            count += 1

    thread = threading.Thread(target=spin)
    thread.start()
    try:
        before = count
        metrics.discrete_frechet_distance(a, b)  # ~10^8 cells
        during = count - before
    finally:
        running = False
        thread.join()
    assert during > 1000
