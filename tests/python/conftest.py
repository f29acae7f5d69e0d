"""Shared pytest configuration: which tests are ``slow`` (closed loop, hardware, benchmarks).

``make test`` runs everything; ``make test-fast`` (``pytest -m "not slow"``) skips these. A test
is slow when its module is listed here, its name says it runs a closed loop, a benchmark or the
demo, or it carries ``@pytest.mark.slow`` itself.
"""

from __future__ import annotations

import pytest

#: modules whose every test drives a closed loop, a serial device or a benchmark
SLOW_MODULES = {
    "test_hardware_run", "test_hardware_sim_plant", "test_hardware_session", "test_hardware_link",
    "test_hardware_emulator", "test_hardware_realtime", "test_bench_serial", "test_sim_bench", "test_recovery_cli",
    "test_device_sim",
}
#: words in a test's name that mean a closed loop, a benchmark or the demo
SLOW_WORDS = ("closed_loop", "bench", "demo", "lockstep", "real_time", "seeded_paper_runs", "large_problem",
              "simulated_experiments")


def pytest_collection_modifyitems(config, items):
    for item in items:
        module = item.module.__name__.rpartition(".")[2] if item.module else ""
        if module in SLOW_MODULES or any(word in item.name for word in SLOW_WORDS):
            item.add_marker(pytest.mark.slow)


# ---------------------------------------------------------------------------------------------
# runs shared by the whole session (simulated once, read by several test modules: never modify them)

#: the seeded paper runs: paper preset, seed 1 (the default), fast PSD, the camera calibrated first
PAPER_FAST = {"run": {"psd_mode": "fast"}}


@pytest.fixture(scope="session")
def paper_fast_run():
    """``paper_fast_run(shape)`` -> ``(cfg, recording)``: the seeded paper run on the built-in
    ``shape`` ("sinusoid" or "step90"), simulated once per session (test_simulate, test_fusion)."""
    from psdtrace import config
    from psdtrace.simulate import simulate

    runs: dict = {}

    def run(shape: str):
        if shape not in runs:
            cfg = config.from_dict({"contour": {"builtin": shape}, **PAPER_FAST})
            runs[shape] = (cfg, simulate(cfg))
        return runs[shape]

    return run
