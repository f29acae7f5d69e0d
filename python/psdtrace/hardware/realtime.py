"""Real-time scheduling for the control loop (Linux ``SCHED_FIFO``), when the process may have it.

A 1 kHz loop in Python on a loaded machine misses periods by milliseconds under the default
time-sharing scheduler; under ``SCHED_FIFO`` the loop thread (and the threads it starts, which
inherit the policy) preempt ordinary work. It needs root or ``CAP_SYS_NICE`` (or an
``rtprio`` limit); without them the context manager leaves scheduling alone and says so.
Only for threads that block (on I/O, on a queue): a busy ``SCHED_FIFO`` thread starves the CPU.
"""

from __future__ import annotations

import contextlib
import os
from typing import Iterator


@contextlib.contextmanager
def realtime_scheduling(priority: int = 50) -> Iterator[bool]:
    """Run the calling thread under ``SCHED_FIFO`` at ``priority`` (1-99) inside the block;
    yields whether it was granted, and restores the previous policy afterwards."""
    if not 1 <= int(priority) <= 99:
        raise ValueError(f"priority must be in [1, 99] (got {priority})")
    if not hasattr(os, "sched_setscheduler"):
        yield False
        return
    try:
        previous = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (PermissionError, OSError):
        yield False
        return
    try:
        yield True
    finally:
        os.sched_setscheduler(0, previous[0], previous[1])


_MCL_CURRENT, _MCL_FUTURE = 1, 2  # <sys/mman.h> on Linux


@contextlib.contextmanager
def lock_memory() -> Iterator[bool]:
    """Lock the process's pages in RAM inside the block (``mlockall(MCL_CURRENT | MCL_FUTURE)``)
    where permitted (root, ``CAP_IPC_LOCK`` or a large enough ``RLIMIT_MEMLOCK``), so the loop
    never waits on a page fault; yields whether it was granted, and unlocks afterwards."""
    import ctypes
    import ctypes.util
    import sys

    if not sys.platform.startswith("linux"):
        yield False
        return
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        granted = libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) == 0
    except (OSError, AttributeError):
        yield False
        return
    try:
        yield granted
    finally:
        if granted:
            libc.munlockall()
