"""CAD in and out: DXF drawings read into one path (ezdxf), checked against the analytic
geometry the drawing was made of; DXF and SVG written and read back."""

from __future__ import annotations

import math
import random
import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import pytest

from psdtrace import cad
from psdtrace.contour_export import export_contour
from psdtrace.contour_io import read_contour, write_contour_csv

MM = 1e-3


def _segment_distance(points, a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    t = np.clip(((points - a) @ d) / (d @ d), 0.0, 1.0)
    return np.hypot(*(points - (a + t[:, None] * d)).T)


class Part:
    """A profile made of a line, an arc (drawn backwards), a polyline with a bulge arc, a
    spline and a line drawn backwards, in millimetres. ``distance(points)`` [mm]: to the analytic
    profile (exact for lines and arcs, a dense sampling of the spline)."""

    arc_center, arc_radius = np.array([-10.0, 0.0]), 10.0          # ARC: the bump over -20..0
    bulge_center, bulge_radius = np.array([15.0, 0.0]), 5.0        # LWPOLYLINE bulge: 10..20
    spline_fit = [(30.0, 0.0), (33.0, 2.0), (37.0, 2.0), (40.0, 0.0)]

    def __init__(self, scale=1.0):
        self.scale = scale  # drawing units per mm

    def add_to(self, space, order=None, layer="0"):
        s = self.scale
        items = [
            lambda: space.add_line((-50 * s, 0), (-20 * s, 0), dxfattribs={"layer": layer}),
            lambda: space.add_arc((-10 * s, 0), 10 * s, 0, 180, dxfattribs={"layer": layer}),
            lambda: space.add_lwpolyline([(0, 0, 0), (10 * s, 0, -1.0), (20 * s, 0, 0), (30 * s, 0, 0)],
                                         format="xyb", dxfattribs={"layer": layer}),
            lambda: space.add_spline([(x * s, y * s) for x, y in self.spline_fit], dxfattribs={"layer": layer}),
            lambda: space.add_line((60 * s, 0), (40 * s, 0), dxfattribs={"layer": layer}),
        ]
        for index in order or range(len(items)):
            items[index]()

    def spline_points(self, document_path):
        doc = ezdxf.readfile(document_path)
        spline = [e for e in doc.modelspace() if e.dxftype() == "SPLINE"][0]
        return np.array([(v.x, v.y) for v in spline.construction_tool().approximate(20000)]) / self.scale

    def distance(self, points_mm, spline_mm):
        y, z = points_mm[:, 0], points_mm[:, 1]
        candidates = [_segment_distance(points_mm, (-50, 0), (-20, 0)),
                      _segment_distance(points_mm, (20, 0), (30, 0)),
                      _segment_distance(points_mm, (0, 0), (10, 0)),
                      _segment_distance(points_mm, (40, 0), (60, 0))]
        on_arc = (y >= -20) & (y <= 0) & (z >= 0)
        candidates.append(np.where(on_arc, np.abs(np.hypot(y + 10, z) - 10), np.inf))
        on_bulge = (y >= 10) & (y <= 20) & (z >= 0)
        candidates.append(np.where(on_bulge, np.abs(np.hypot(y - 15, z) - 5), np.inf))
        spline_d = np.min(np.hypot(points_mm[:, None, 0] - spline_mm[None, :, 0],
                                   points_mm[:, None, 1] - spline_mm[None, :, 1]), axis=1)
        candidates.append(spline_d)
        return np.min(np.vstack(candidates), axis=0)


def _write_part(path, units=4, scale=1.0, order=None, layer="0"):
    doc = ezdxf.new("R2000", units=units)
    doc.header["$INSUNITS"] = units
    Part(scale).add_to(doc.modelspace(), order, layer)
    doc.saveas(path)
    return path


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_part_of_every_entity_kind_chains_into_one_path_on_the_geometry(tmp_path, seed):
    order = list(range(5))
    random.Random(seed).shuffle(order)
    path = _write_part(tmp_path / "part.dxf", order=order)
    result = cad.read_dxf(path, chord=0.01 * MM)
    points = result.points
    assert result.pieces == 5 and not result.closed and result.unit == "Millimeters"
    # one path from the end of larger drawing x (towards -y, as the runs), drawing x -> y, y -> z
    np.testing.assert_allclose(points[0], [0.06, 0.0], atol=1e-12)
    np.testing.assert_allclose(points[-1], [-0.05, 0.0], atol=1e-12)
    assert np.all(np.hypot(*np.diff(points, axis=0).T) > 0)
    spline = Part().spline_points(path)
    mm_points = points / MM
    assert np.max(Part().distance(mm_points, spline)) < 2e-3  # every vertex on the drawing (spline: 2 µm)
    # chord error: the middle of every chord stays within the chord tolerance of the profile
    middles = 0.5 * (mm_points[1:] + mm_points[:-1])
    assert np.max(Part().distance(middles, spline)) <= 0.01 + 1e-3
    # the arcs are sampled, not left as chords: the bump reaches its top
    assert points[:, 1].max() == pytest.approx(0.010, abs=1e-5)
    # length: lines 30 + 10 + 10 + 20, arcs pi*10 + pi*5, spline ~ its own length
    spline_length = np.sum(np.hypot(*np.diff(spline, axis=0).T))
    expected = (70 + 15 * math.pi + spline_length) * MM
    assert np.sum(np.hypot(*np.diff(points, axis=0).T)) == pytest.approx(expected, rel=5e-4)  # chords: shorter


def test_a_finer_chord_gives_more_points_and_a_smaller_chord_error(tmp_path):
    path = _write_part(tmp_path / "part.dxf")
    coarse = cad.read_dxf(path, chord=0.1 * MM).points
    fine = cad.read_dxf(path, chord=0.001 * MM).points
    assert len(fine) > 3 * len(coarse)
    arc = coarse[(coarse[:, 0] < -0.0001) & (coarse[:, 0] > -0.0199) & (coarse[:, 1] > 0)]
    middle = 0.5 * (arc[1:] + arc[:-1])
    sagitta = 0.010 - np.hypot(middle[:, 0] + 0.010, middle[:, 1])
    assert sagitta.max() <= 0.1 * MM + 1e-12 and sagitta.max() > 0.03 * MM  # near the tolerance, not far below


@pytest.mark.parametrize("units,scale", [(1, 1 / 25.4), (6, 1e-3), (5, 0.1), (13, 1000.0)])
def test_insunits_are_honoured(tmp_path, units, scale):
    reference = cad.read_dxf(_write_part(tmp_path / "mm.dxf"), chord=0.01 * MM).points
    other = cad.read_dxf(_write_part(tmp_path / "other.dxf", units=units, scale=scale), chord=0.01 * MM).points
    assert other.shape == reference.shape
    np.testing.assert_allclose(other, reference, atol=1e-9)


def test_a_drawing_without_units_is_read_as_mm_with_a_warning(tmp_path):
    path = _write_part(tmp_path / "plain.dxf", units=0)
    with pytest.warns(cad.CadUnitsWarning, match="no units"):
        result = cad.read_dxf(path)
    assert result.metres_per_unit == 1e-3 and result.warnings
    np.testing.assert_allclose(result.points[0], [0.06, 0.0])


def test_flip_reverses_the_direction(tmp_path):
    path = _write_part(tmp_path / "part.dxf")
    forward = cad.read_dxf(path).points
    np.testing.assert_array_equal(cad.read_dxf(path, flip=True).points, forward[::-1])
    np.testing.assert_array_equal(read_contour(path, flip=True), forward[::-1])


def test_layers_pick_one_of_several_disjoint_paths(tmp_path):
    doc = ezdxf.new("R2000", units=4)
    space = doc.modelspace()
    Part().add_to(space, layer="PROFILE")
    space.add_lwpolyline([(0, 50), (30, 60), (60, 50)], dxfattribs={"layer": "Fixture"})
    space.add_text("part 17", dxfattribs={"layer": "NOTES"})
    doc.saveas(tmp_path / "two.dxf")
    with pytest.raises(ValueError, match=r"2 disjoint paths.*--layer.*Fixture, PROFILE") as error:
        cad.read_dxf(tmp_path / "two.dxf")
    assert "\n" not in str(error.value)
    profile = cad.read_dxf(tmp_path / "two.dxf", layer="profile")  # case-insensitive, as in CAD programs
    assert profile.layers == ["PROFILE"] and profile.pieces == 5
    fixture = cad.read_dxf(tmp_path / "two.dxf", layer="Fixture").points
    np.testing.assert_allclose(fixture, [[0.06, 0.05], [0.03, 0.06], [0, 0.05]])
    with pytest.raises(ValueError, match=r"no path on layer 'NOTES'"):
        cad.read_dxf(tmp_path / "two.dxf", layer="NOTES")


def test_ends_within_the_join_tolerance_are_joined_and_farther_ones_are_not(tmp_path):
    doc = ezdxf.new("R2000", units=4)
    space = doc.modelspace()
    space.add_line((0, 0), (10, 0))
    space.add_line((10.004, 0.003), (20, 5))  # a 5 µm gap
    doc.saveas(tmp_path / "gap.dxf")
    joined = cad.read_dxf(tmp_path / "gap.dxf", join_tolerance=0.01 * MM)
    assert joined.pieces == 2 and len(joined.points) == 3
    with pytest.raises(ValueError, match="2 disjoint paths"):
        cad.read_dxf(tmp_path / "gap.dxf", join_tolerance=0.001 * MM)


@pytest.mark.parametrize("case,message", [
    ("empty", "no usable path"),
    ("text", "no usable path"),
    ("branch", "branches at"),
    ("garbage", "not a readable DXF"),
])
def test_bad_drawings_are_one_line_errors(tmp_path, case, message):
    path = tmp_path / f"{case}.dxf"
    if case == "garbage":
        path.write_text("this is not a drawing\n")
    else:
        doc = ezdxf.new("R2000", units=4)
        space = doc.modelspace()
        if case == "text":
            space.add_text("hello")
            space.add_line((1, 1), (1, 1))  # zero length: not a path
        if case == "branch":
            space.add_line((0, 0), (10, 0))
            space.add_line((10, 0), (20, 0))
            space.add_line((10, 0), (10, 10))
        doc.saveas(path)
    with pytest.raises(ValueError, match=message) as error:
        cad.read_dxf(path)
    assert "\n" not in str(error.value) and str(path) in str(error.value)


def test_a_closed_polyline_and_a_circle_are_loops(tmp_path):
    doc = ezdxf.new("R2000", units=4)
    doc.modelspace().add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 10)], close=True)
    doc.saveas(tmp_path / "square.dxf")
    square = cad.read_dxf(tmp_path / "square.dxf")
    assert square.closed
    np.testing.assert_allclose(square.points[0], square.points[-1])
    assert len(square.points) == 5
    doc = ezdxf.new("R2000", units=4)
    doc.modelspace().add_circle((5, 5), 3)
    doc.saveas(tmp_path / "circle.dxf")
    circle = cad.read_dxf(tmp_path / "circle.dxf", chord=0.001 * MM).points
    np.testing.assert_allclose(np.hypot(circle[:, 0] - 0.005, circle[:, 1] - 0.005), 0.003, atol=1e-12)


def test_polyline_r12_with_bulges_equals_the_lwpolyline(tmp_path):
    vertices = [(0, 0, 0.4), (10, 0, 0), (20, 5, -0.7), (30, 5, 0)]
    doc = ezdxf.new("R2000", units=4)
    doc.modelspace().add_lwpolyline(vertices, format="xyb")
    doc.saveas(tmp_path / "lw.dxf")
    doc12 = ezdxf.new("R12")
    doc12.header["$INSUNITS"] = 4
    polyline = doc12.modelspace().add_polyline2d([(x, y) for x, y, _ in vertices])
    for vertex, (_, _, bulge) in zip(polyline.vertices, vertices):
        vertex.dxf.bulge = bulge
    doc12.saveas(tmp_path / "r12.dxf")
    a = cad.read_dxf(tmp_path / "lw.dxf").points
    with pytest.warns(cad.CadUnitsWarning) if ezdxf.readfile(tmp_path / "r12.dxf").header.get("$INSUNITS", 0) == 0 \
            else _nothing():
        b = cad.read_dxf(tmp_path / "r12.dxf").points
    np.testing.assert_allclose(a, b, atol=1e-12)


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_bulge_arcs_are_exact(tmp_path):
    rng = np.random.default_rng(4)
    for _ in range(20):
        p0, p1 = rng.uniform(-50, 50, 2), rng.uniform(-50, 50, 2)
        bulge = float(rng.uniform(-3, 3))
        points = cad.bulge_points(p0, p1, bulge, 0.01)
        theta = 4 * math.atan(bulge)
        chord = np.hypot(*(p1 - p0))
        radius = chord / (2 * abs(math.sin(theta / 2)))
        # the centre from three points on the circle is equidistant from all of them
        centre = _circle_centre(points[0], points[len(points) // 2], points[-1])
        np.testing.assert_allclose(np.hypot(*(points - centre).T), radius, rtol=1e-9)
        # the turn direction has the bulge's sign (counter-clockwise for > 0)
        a, b = points[1] - points[0], points[2] - points[1]
        cross = a[0] * b[1] - a[1] * b[0]
        assert np.sign(cross) in (0.0, np.sign(bulge))
        np.testing.assert_array_equal(points[0], p0)
        np.testing.assert_array_equal(points[-1], p1)


def _circle_centre(a, b, c):
    matrix = 2 * np.array([b - a, c - a])
    rhs = np.array([b @ b - a @ a, c @ c - a @ a])
    return np.linalg.solve(matrix, rhs)


# ---------------------------------------------------------------------------------------------
# out


def _random_contour(seed):
    rng = np.random.default_rng(seed)
    y = np.sort(rng.uniform(-0.1, 0.1, 200))[::-1]
    return np.column_stack([y, 0.01 * np.sin(40 * y) + rng.normal(0, 1e-4, len(y))])


@pytest.mark.parametrize("version", ["R2000", "R12"])
def test_dxf_export_reads_back_within_a_micrometre(tmp_path, version):
    contour = _random_contour(1)
    path = tmp_path / "contour.dxf"
    export_contour(contour, path, "dxf", dxf_version=version)
    doc = ezdxf.readfile(path)
    assert doc.dxfversion == ("AC1015" if version == "R2000" else "AC1009")
    entities = list(doc.modelspace())
    assert [e.dxftype() for e in entities] == (["LWPOLYLINE"] if version == "R2000" else ["POLYLINE"])
    raw = np.array([(p[0], p[1]) for p in entities[0].get_points("xy")]) if version == "R2000" else \
        np.array([(v.dxf.location.x, v.dxf.location.y) for v in entities[0].vertices])
    np.testing.assert_allclose(raw * MM, contour, atol=1e-6)  # drawing units are mm
    flip = bool(contour[0, 0] < contour[-1, 0])
    if version == "R2000":
        assert doc.header["$INSUNITS"] == 4
        back = cad.read_dxf(path, flip=flip).points
    else:  # R12 has no $INSUNITS: read as mm, with the warning
        with pytest.warns(cad.CadUnitsWarning):
            back = cad.read_dxf(path, flip=flip).points
    assert back.shape == contour.shape and np.max(np.abs(back - contour)) < 1e-6


def test_svg_export_is_mm_with_z_up_and_reads_back_within_a_micrometre(tmp_path):
    contour = _random_contour(2)
    path = tmp_path / "contour.svg"
    export_contour(contour, path)
    root = ET.parse(path).getroot()
    ns = {"svg": "http://www.w3.org/2000/svg"}
    assert root.get("width").endswith("mm") and root.get("height").endswith("mm")
    view = [float(v) for v in root.get("viewBox").split()]
    assert view[2] == pytest.approx(float(root.get("width")[:-2])) and view[3] == pytest.approx(float(root.get("height")[:-2]))
    polylines = root.findall("svg:polyline", ns)
    assert len(polylines) == 1 and polylines[0].get("transform") is None
    pairs = np.array([[float(v) for v in pair.split(",")] for pair in polylines[0].get("points").split()])
    back = np.column_stack([pairs[:, 0], -pairs[:, 1]]) * MM
    assert np.max(np.abs(back - contour)) < 1e-6
    # the highest point of the contour is at the top of the picture (smallest SVG y)
    assert np.argmin(pairs[:, 1]) == np.argmax(contour[:, 1])
    # every point inside the view box
    assert np.all(pairs[:, 0] >= view[0]) and np.all(pairs[:, 0] <= view[0] + view[2])
    assert np.all(pairs[:, 1] >= view[1]) and np.all(pairs[:, 1] <= view[1] + view[3])


def test_csv_export_and_format_errors(tmp_path):
    contour = _random_contour(3)
    export_contour(contour, tmp_path / "c.csv")
    np.testing.assert_allclose(read_contour(tmp_path / "c.csv"), contour, atol=1e-9)
    with pytest.raises(ValueError, match="format must be one of"):
        export_contour(contour, tmp_path / "c.png")
    with pytest.raises(ValueError, match="DXF version"):
        export_contour(contour, tmp_path / "c.dxf", dxf_version="R14")
    with pytest.raises(ValueError, match="layer applies only"):
        write_contour_csv(tmp_path / "d.csv", contour)
        read_contour(tmp_path / "d.csv", layer="X")


# ---------------------------------------------------------------------------------------------
# a drawing as the simulated contour ([contour] file = "part.dxf")


def _config(tmp_path, contour: dict):
    from psdtrace import config as config_module

    return config_module.from_dict({"run": {"calibrate": False}, "contour": contour}, source="test.toml",
                                   base_dir=str(tmp_path))


def test_config_contour_from_a_dxf_layer(tmp_path):
    doc = ezdxf.new("R2000", units=4)
    Part().add_to(doc.modelspace(), layer="PROFILE")
    doc.modelspace().add_line((0, 40), (10, 40), dxfattribs={"layer": "NOTES"})
    doc.saveas(tmp_path / "part.dxf")
    cfg = _config(tmp_path, {"file": "part.dxf", "layer": "PROFILE", "chord": "0.005mm"})
    expected = cad.read_dxf(tmp_path / "part.dxf", layer="PROFILE", chord=0.005 * MM).points
    np.testing.assert_array_equal(cfg.contour_points, expected)
    assert cfg.contour_name == "part.dxf"
    flipped = _config(tmp_path, {"file": "part.dxf", "layer": "PROFILE", "chord": 5e-6, "flip": True})
    np.testing.assert_array_equal(flipped.contour_points, expected[::-1])


@pytest.mark.parametrize("contour,message", [
    ({"file": "part.dxf"}, r"\[contour\] file: .*2 disjoint paths.*layer"),
    ({"file": "part.dxf", "layer": "NOPE"}, r"\[contour\] file: .*no path on layer 'NOPE'"),
    ({"file": "part.dxf", "layer": "PROFILE", "chord": "-1mm"}, r"^test.toml: \[contour\] chord must be > 0"),
    ({"file": "part.dxf", "layer": "PROFILE", "chord": "1 parsec"}, r"unknown unit"),
    ({"file": "part.dxf", "layer": "PROFILE", "flip": "yes"}, r"flip must be true or false"),
    ({"builtin": "sinusoid", "layer": "PROFILE"}, r"layer applies only with file"),
    ({"file": "c.csv", "layer": "PROFILE"}, r"layer applies only to a CAD drawing"),
])
def test_config_dxf_errors_name_the_section_and_key(tmp_path, contour, message):
    from psdtrace.config import ConfigError

    doc = ezdxf.new("R2000", units=4)
    Part().add_to(doc.modelspace(), layer="PROFILE")
    doc.modelspace().add_line((0, 40), (10, 40), dxfattribs={"layer": "NOTES"})
    doc.saveas(tmp_path / "part.dxf")
    write_contour_csv(tmp_path / "c.csv", np.array([[0.1, 0.0], [-0.1, 0.0]]))
    with pytest.raises(ConfigError, match=message) as error:
        _config(tmp_path, contour)
    assert "\n" not in str(error.value)


def test_the_example_part_and_config_load(tmp_path):
    import os

    from psdtrace import config as config_module

    examples = os.path.join(os.path.dirname(__file__), "..", "..", "examples")
    cfg = config_module.load(os.path.join(examples, "deburring_part.toml"))
    machined = cad.read_dxf(os.path.join(examples, "deburring_part.dxf"), layer="AS_MACHINED").points
    np.testing.assert_array_equal(cfg.contour_points, machined)
    nominal = cad.read_dxf(os.path.join(examples, "deburring_part.dxf"), layer="PROFILE").points
    assert machined[:, 1].max() == pytest.approx(0.0195, abs=1e-4) and nominal[0, 0] == machined[0, 0] == 0.11
    # the committed drawing is what the generator writes
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_part", os.path.join(examples, "make_deburring_part.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    regenerated = cad.read_dxf(module.main(str(tmp_path / "again.dxf")), layer="PROFILE").points
    np.testing.assert_array_equal(regenerated, nominal)


@pytest.mark.parametrize("fmt", ["csv", "dxf"])
def test_export_refuses_its_input_or_a_directory_as_the_output(tmp_path, fmt):
    import subprocess
    import sys

    source = tmp_path / f"c.{fmt}"
    if fmt == "dxf":
        export_contour(_random_contour(5), source, "dxf")
    else:
        write_contour_csv(source, _random_contour(5))
    before = source.read_bytes()
    for output, message in ((str(source), "is the input"), (str(tmp_path), "is a directory")):
        result = subprocess.run([sys.executable, "-m", "psdtrace", "export", str(source), "--format", fmt,
                                 "--output", output], capture_output=True, text=True)
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert message in result.stderr
    assert source.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary left
