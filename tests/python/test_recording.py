import h5py
import numpy as np
import pytest

from psdtrace import recording


def test_round_trip_is_exact_and_readable_by_plain_h5py(tmp_path):
    rng = np.random.default_rng(0)
    groups = {
        "telemetry": {"time": np.arange(5000) * 1e-3, "encoder_counts": rng.integers(-2**40, 2**40, (5000, 2))},
        "psd": {"valid": rng.random(100) > 0.5, "u": rng.normal(size=100)},
    }
    path = tmp_path / "run.h5"
    recording.save(path, recording.Recording(groups, attrs={"seed": 7}, texts={"config": "[run]\nseed = 7\n"}))
    loaded = recording.load(path)
    assert loaded.attrs["seed"] == 7 and loaded.attrs["format_version"] == recording.FORMAT_VERSION
    assert loaded.texts["config"].startswith("[run]")
    for name, arrays in groups.items():
        for key, array in arrays.items():
            np.testing.assert_array_equal(loaded[name][key], array)
    with h5py.File(path) as handle:  # no psdtrace needed to read it
        np.testing.assert_array_equal(handle["telemetry/time"][()], groups["telemetry"]["time"])
    assert not (tmp_path / "run.h5.partial").exists()


def test_bad_files_are_clear_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        recording.load(tmp_path / "missing.h5")
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(ValueError, match="not an HDF5 recording"):
        recording.load(tmp_path / "text.h5")
    with h5py.File(tmp_path / "other.h5", "w") as handle:
        handle["x"] = 1
    with pytest.raises(ValueError, match="not a psdtrace recording"):
        recording.load(tmp_path / "other.h5")
    with pytest.raises(KeyError, match="no group 'truth'"):
        recording.Recording({"psd": {}})["truth"]
