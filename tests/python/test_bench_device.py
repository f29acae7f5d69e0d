"""``psdtrace bench device``: the figures are there and consistent (no timing asserted)."""

from __future__ import annotations

import shutil

import pytest

from psdtrace.bench import BENCHMARKS
from psdtrace.bench import device


@pytest.mark.skipif(shutil.which("cc") is None or shutil.which("size") is None, reason="needs cc and size")
def test_code_size_has_no_global_state_and_the_table_is_the_difference():
    sizes = device.code_size()["host"]
    table, bitwise = sizes["crc_table"], sizes["crc_bitwise"]
    assert table["bss"] == bitwise["bss"] == 0 and table["data"] == bitwise["data"] == 0  # no global state
    assert 1024 - 100 <= table["text"] - bitwise["text"] <= 1024 + 400  # the 1 KiB CRC table (+ its use)
    assert 2000 < bitwise["text"] < 30000


def test_bench_device_reports_cycles_for_both_builds():
    assert BENCHMARKS["device"][0] == "device"
    result = device.run(quick=True)
    builds = [key for key in ("Os", "O2", "installed_release") if key in result]
    assert builds
    for key in builds:
        figures = result[key]
        if "error" in figures:
            pytest.skip(figures["error"])
        receive, encode = figures["receive_cycles_per_byte"], figures["encode_cycles_per_1kB_telemetry"]
        assert 0 < receive["mean"] <= receive["worst"]
        assert encode["payload_bytes"] == 1020 and encode["frame_bytes"] >= 1020 + 12 + 1
        assert 0 < encode["best"] <= encode["median"] <= encode["p99"] <= encode["max_observed"]
    assert result["context_bytes"]["psdtrace_device"] > result["context_bytes"]["psdtrace_receiver"] > 0
