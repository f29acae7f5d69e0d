"""Smoke run of ``psdtrace bench serial --quick``: the keys, and that nothing was lost."""

from psdtrace.bench import BENCHMARKS
from psdtrace.bench import serial


def test_serial_benchmark_quick_reports_the_keys_and_loses_nothing():
    assert BENCHMARKS["serial"] == ("serial", serial.run)
    result = serial.run(quick=True)
    assert result["mb_per_s"] > 0 and result["frames_per_s"] > 0 and 0 < result["cpu_fraction"]
    assert set(result["jitter_ms"]) == {"p50", "p99", "max"} == set(result["jitter_ms_emulator"])
    assert result["jitter_ms"]["p50"] <= result["jitter_ms"]["p99"] <= result["jitter_ms"]["max"]
    assert result["control_ticks"] == serial.JITTER_TICKS[0]
    assert result["frames_lost"] == 0 and result["link_errors"] == 0
    assert result["frame_bytes"] == len(serial.p.encode(serial._telemetry(0, serial.PSD_ROWS), 0))
