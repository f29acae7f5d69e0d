"""Smoke run of the metrics benchmark (quick sizes): keys present and C++ agrees with NumPy."""

from psdtrace.bench import BENCHMARKS


def test_metrics_benchmark_quick_run_agrees():
    key, function = BENCHMARKS["metrics"]
    assert key == "metrics"
    result = function(True)
    assert set(result) == {"closest_points", "discrete_frechet", "discrete_frechet_close"}
    assert all(part["agree"] for part in result.values())
    for part in result.values():
        assert part["cpp_seconds"] > 0 and part["speedup"] > 0
