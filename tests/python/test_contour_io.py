import numpy as np
import pytest

from psdtrace.contour_io import read_contour_csv, write_contour_csv


def test_round_trip(tmp_path):
    points = np.random.default_rng(1).uniform(-0.1, 0.1, size=(50, 2))
    path = tmp_path / "c.csv"
    write_contour_csv(path, points)
    np.testing.assert_allclose(read_contour_csv(path), points, rtol=1e-8, atol=1e-12)


def test_columns_by_name(tmp_path):
    path = tmp_path / "c.csv"
    path.write_text("z,y,extra\n1,2,9\n3,4,9\n")
    np.testing.assert_array_equal(read_contour_csv(path), [[2, 1], [4, 3]])


@pytest.mark.parametrize(
    "text, message",
    [("y,x\n1,2\n3,4\n", "missing column 'z'"), ("y,z\n1,2\n", "at least 2 points"), ("y,z\n1,a\n2,3\n", ":2: expected two numbers"), ("", "empty file")],
)
def test_bad_files(tmp_path, text, message):
    path = tmp_path / "c.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        read_contour_csv(path)
    with pytest.raises(FileNotFoundError):
        read_contour_csv(tmp_path / "nope.csv")
