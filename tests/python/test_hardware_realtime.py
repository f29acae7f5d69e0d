"""realtime_scheduling: SCHED_FIFO inside the block when permitted, the old policy after."""

import os

import pytest

from psdtrace.hardware.realtime import realtime_scheduling


def test_policy_is_set_inside_and_restored_after():
    before = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    with realtime_scheduling(10) as granted:
        inside = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before
    if granted:
        assert inside == (os.SCHED_FIFO, 10)
    else:  # not permitted: left alone
        assert inside == before


def test_bad_priority_names_the_field():
    with pytest.raises(ValueError, match=r"priority must be in \[1, 99\] \(got 0\)"):
        with realtime_scheduling(0):
            pass
