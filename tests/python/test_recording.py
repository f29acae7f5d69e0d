import h5py
import numpy as np
import pytest

from psdtrace import errors, recording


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


def _write_format_1(path, rng):
    """A recording as psdtrace wrote it before format 2: the tool centre named `tip`."""
    groups = {"telemetry": {"time": np.arange(50) * 1e-3, "encoder_tip": rng.normal(size=(50, 2))},
              "truth": {"tip": rng.normal(size=(50, 2)), "joints": rng.normal(size=(50, 2))}}
    with h5py.File(path, "w") as handle:
        handle.attrs["format"] = recording.FORMAT
        handle.attrs["format_version"] = 1
        for group, arrays in groups.items():
            for name, array in arrays.items():
                handle[f"{group}/{name}"] = array
    return groups


def test_a_format_1_recording_reads_under_the_new_names_and_the_old_ones_still_answer(tmp_path, capfd):
    groups = _write_format_1(tmp_path / "old.h5", np.random.default_rng(3))
    loaded = recording.load(tmp_path / "old.h5")
    assert set(loaded["telemetry"]) == {"time", "encoder_tool_centre"}
    assert set(loaded["truth"]) == {"tool_centre", "joints"}
    np.testing.assert_array_equal(loaded["truth"]["tool_centre"], groups["truth"]["tip"])
    np.testing.assert_array_equal(loaded["telemetry"]["encoder_tool_centre"], groups["telemetry"]["encoder_tip"])
    assert capfd.readouterr().err == ""  # reading an old file is not a deprecation
    errors._SAID.clear()
    np.testing.assert_array_equal(loaded["truth"]["tip"], groups["truth"]["tip"])  # old name: deprecated
    np.testing.assert_array_equal(loaded["truth"].get("tip"), groups["truth"]["tip"])
    err = capfd.readouterr().err.strip().splitlines()
    assert err == ["psdtrace: deprecated: recording dataset truth/tip is now truth/tool_centre"]
    assert loaded["truth"].get("nothing") is None
    with pytest.raises(KeyError):
        loaded["truth"]["nothing"]
    # saved again, it is a current-format file under the new names only
    recording.save(tmp_path / "new.h5", loaded)
    with h5py.File(tmp_path / "new.h5") as handle:
        assert handle.attrs["format_version"] == recording.FORMAT_VERSION == 2
        assert set(handle["truth"]) == {"tool_centre", "joints"}


def test_a_recording_from_a_newer_psdtrace_is_refused(tmp_path):
    with h5py.File(tmp_path / "future.h5", "w") as handle:
        handle.attrs["format"] = recording.FORMAT
        handle.attrs["format_version"] = recording.FORMAT_VERSION + 1
    with pytest.raises(ValueError, match="newer than this psdtrace reads"):
        recording.load(tmp_path / "future.h5")


def test_a_group_given_to_a_recording_answers_old_names_too():
    run = recording.Recording({"truth": {"tool_centre": np.zeros((3, 2))}})
    assert run["truth"]["tip"].shape == (3, 2)
    run.groups["telemetry"] = {"encoder_tool_centre": np.ones((3, 2))}  # set after construction
    assert run["telemetry"]["encoder_tip"].sum() == 6
