"""Contour geometry against shapely and NumPy references; built-in shapes; bad inputs."""

import numpy as np
import pytest
from shapely.geometry import LineString, Point
from shapely.ops import nearest_points

from psdtrace import sim
from psdtrace.contour_io import write_contour_csv


def reference_queries(points, queries):
    line = LineString(points)
    closest = np.array([np.asarray(nearest_points(line, Point(q))[0].coords[0]) for q in queries])
    distance = np.array([line.distance(Point(q)) for q in queries])
    arc = np.array([line.project(Point(q)) for q in queries])
    return closest, distance, arc


def height(points, y):
    order = np.argsort(points[:, 0])
    return np.interp(y, points[order, 0], points[order, 1])


@pytest.mark.parametrize("name", ["sinusoid", "step90"])
def test_closest_point_distance_sign_and_arc_length_match_shapely(name):
    contour = sim.contour(name)
    points = contour.points
    rng = np.random.default_rng(17)
    queries = np.column_stack([rng.uniform(-0.105, 0.105, 2000), rng.uniform(-0.06, 0.06, 2000)])
    closest, normals, tangents, distances, arcs = contour.query(queries)
    ref_closest, ref_distance, ref_arc = reference_queries(points, queries)
    np.testing.assert_allclose(np.abs(distances), ref_distance, atol=1e-12)
    np.testing.assert_allclose(closest, ref_closest, atol=1e-9)
    np.testing.assert_allclose(arcs, ref_arc, atol=1e-9)
    if name == "sinusoid":  # a height profile: sign = above/below (step90's walls are vertical)
        above = queries[:, 1] > height(points, queries[:, 0])
        np.testing.assert_array_equal(distances > 0, above)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", normals, tangents), 0.0, atol=1e-12)
    # The normal points from the contour to the query point when outside, away from it inside.
    far = ref_distance > 1e-6
    direction = (queries - closest)[far] / ref_distance[far, None]
    np.testing.assert_allclose(normals[far] * np.sign(distances[far])[:, None], direction, atol=1e-6)


def test_sinusoid_is_the_documented_shape():
    contour = sim.contour("sinusoid")
    points = contour.points
    assert points[0, 0] == pytest.approx(0.11) and points[-1, 0] == pytest.approx(-0.11)
    np.testing.assert_allclose(points[:, 1], 0.02 * np.sin(2 * np.pi * points[:, 0] / (0.2 / 1.5)), atol=1e-15)
    assert abs(points[:, 1].mean()) < 1e-12
    assert contour.direction == -1
    custom = sim.contour("sinusoid", amplitude=0.01, period=0.2, segments=500)
    assert custom.segment_count == 500
    assert np.abs(custom.points[:, 1]).max() == pytest.approx(0.01, rel=1e-4)


def test_step90_block_walls_and_zero_mean():
    points = sim.contour("step90").points
    floor = -0.03 * 0.08 / 0.22
    expected = [[0.11, floor], [0.04, floor], [0.04, floor + 0.03], [-0.04, floor + 0.03], [-0.04, floor], [-0.11, floor]]
    np.testing.assert_allclose(points, expected, atol=1e-15)
    assert np.trapezoid(points[::-1, 1], points[::-1, 0]) == pytest.approx(0.0, abs=1e-15)


def test_csv_contour_round_trip(tmp_path):
    y = np.linspace(0.1, -0.1, 101)
    points = np.column_stack([y, 0.01 * np.cos(30 * y)])
    path = tmp_path / "bump.csv"
    write_contour_csv(path, points)
    contour = sim.contour(path)
    np.testing.assert_allclose(contour.points, points, atol=1e-9)
    assert contour.length == pytest.approx(LineString(points).length, rel=1e-9)
    q = contour.closest([0.0, 0.05])
    assert q.signed_distance == pytest.approx(0.05 - 0.01, abs=1e-4)


def test_touching_finds_both_faces_in_a_concave_corner():
    contour = sim.contour("step90")
    floor = -0.03 * 0.08 / 0.22
    touches = contour.touching([0.044, floor + 0.0045], 0.005)
    assert len(touches) == 2
    assert sorted(round(t.signed_distance, 9) for t in touches) == [0.004, 0.0045]
    assert contour.closest_within([0.0, 0.05], 0.01) is None


def test_bad_inputs_raise_value_errors_naming_the_field():
    with pytest.raises(ValueError, match="amplitude"):
        sim.contour("sinusoid", amplitude=0.2)
    with pytest.raises(ValueError, match="segments"):
        sim.contour("sinusoid", segments=2)
    with pytest.raises(ValueError, match="unknown key contour.step90.radius"):
        sim.contour("step90", radius=1.0)
    with pytest.raises(ValueError, match="rows 1 and 2 coincide"):
        sim.contour(np.array([[0.1, 0.0], [0.0, 0.0], [0.0, 0.0], [-0.1, 0.0]]))
    with pytest.raises(ValueError, match="first and last y"):
        sim.contour(np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.01]]))
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        sim.contour(np.zeros((4, 3)))
    with pytest.raises(TypeError):
        sim.contour("sinusoid").query(np.zeros((3, 2), dtype=np.float32))
