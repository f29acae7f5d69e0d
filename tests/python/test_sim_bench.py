"""Smoke test of ``psdtrace bench world`` (quick): it runs, checks C++ against NumPy, reports its keys."""

from psdtrace.bench import BENCHMARKS


def test_world_benchmark_reports_its_keys():
    key, run = BENCHMARKS["world"]
    assert key == "sim_world"
    result = run(True)
    for name in ("contour_queries_per_s", "numpy_contour_queries_per_s", "contour_ratio",
                 "contact_evaluations_per_s", "contact_realtime_factor_at_10kHz", "camera_frames_per_s",
                 "numpy_camera_frames_per_s", "camera_ratio", "camera_realtime_factor_at_100kSps"):
        assert result[name] > 0
