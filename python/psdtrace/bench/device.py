"""``psdtrace bench device``: size and speed of the C device library (``cpp/device``) for firmware
authors, measured on this host.

* ``code_size``: ``size`` (Berkeley format) of ``psdtrace_device.c`` compiled alone with
  ``cc -Os -std=c99 -c``: ``text`` (code and constant tables, the CRC table's 1 KiB included) and
  ``data`` bytes, for the table CRC (default) and the bitwise CRC
  (``-DPSDTRACE_DEVICE_CRC_TABLE=0``); ``bss`` is 0: the library has no global state (the caller's
  ``psdtrace_device`` struct holds everything; ``context_bytes`` is its size with the default
  macros). The same for Cortex-M4 (``arm-none-eabi-gcc -Os -mcpu=cortex-m4 -mthumb``) when that
  compiler is on the PATH.
* ``receive_cycles_per_byte``: ``psdtrace_receiver_push`` timed byte by byte with the x86 TSC
  (``rdtscp``, reference cycles at the TSC's fixed rate, not core cycles) over a stream of
  frames of every message type (payloads up to 1 kB) and garbage. The stream is fed
  ``repetitions`` times; per byte position the fewest cycles over the repetitions is that
  byte's code-path cost (the interrupts and migrations of single samples left out), ``worst``
  is the largest of those over all positions, ``mean`` their mean. The counter read's own cost
  (fewest cycles of back-to-back reads) is subtracted.
* ``encode_cycles_per_1kB_telemetry``: ``psdtrace_encode_message`` of one telemetry frame with
  a 1020-byte payload (3 joints, 2 force channels, 122 rows of 4 int16 electrode samples):
  ``best`` = fewest TSC cycles over the repetitions (the code path's cost), ``median``, ``p99``
  and ``max_observed`` (the latter include whatever preempted the host). Both libraries are built here, at -Os (what a firmware would
  ship) and at -O2, from the installed sources; without a C compiler the installed host build
  (CMake Release) is measured instead and ``build`` says so.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import tempfile
from typing import Optional

import numpy as np

from psdtrace.hardware import protocol as p

SOURCE_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "device")


def _compiler() -> Optional[str]:
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _size(tool: str, obj: str) -> dict:
    out = subprocess.run([tool, obj], capture_output=True, text=True, check=True).stdout.splitlines()
    text, data, bss = (int(v) for v in out[1].split()[:3])
    return {"text": text, "data": data, "bss": bss}


def code_size() -> dict:
    """``size`` of the library object at -Os (host compiler, and Cortex-M4 when available)."""
    result: dict = {}
    source = os.path.join(SOURCE_DIR, "psdtrace_device.c")
    targets: list[tuple[str, str, list[str], str]] = []
    compiler, host_size = _compiler(), shutil.which("size")
    if compiler and host_size:
        targets.append(("host", compiler, [], host_size))
    arm = shutil.which("arm-none-eabi-gcc")
    arm_size = shutil.which("arm-none-eabi-size")
    if arm and arm_size:
        targets.append(("cortex_m4", arm, ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"], arm_size))
    if not targets:
        return {"error": "no C compiler and size tool found"}
    with tempfile.TemporaryDirectory() as tmp:
        for name, cc, flags, size_tool in targets:
            entry: dict = {}
            for variant, defines in (("crc_table", []), ("crc_bitwise", ["-DPSDTRACE_DEVICE_CRC_TABLE=0"])):
                obj = os.path.join(tmp, f"{name}_{variant}.o")
                command = [cc, "-Os", "-std=c99", "-c", *flags, *defines, source, "-o", obj]
                if subprocess.run(command, capture_output=True).returncode != 0:
                    # a bare-metal compiler without its C library: declare the 4 <string.h> calls
                    command[1:1] = ["-ffreestanding", "-isystem", _string_h_shim(tmp)]
                    subprocess.run(command, check=True, capture_output=True)
                    entry["string_h"] = "declared (no C library installed): memcpy/memset/memmove/strlen are external"
                entry[variant] = _size(size_tool, obj)
            version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
            entry["compiler"] = version
            result[name] = entry
    return result


def _string_h_shim(tmp: str) -> str:
    folder = os.path.join(tmp, "shim")
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "string.h"), "w", encoding="utf-8") as handle:
        handle.write("#include <stddef.h>\nvoid *memcpy(void *, const void *, size_t);\n"
                     "void *memmove(void *, const void *, size_t);\nvoid *memset(void *, int, size_t);\n"
                     "size_t strlen(const char *);\n")
    return folder


def _build_host_library(tmp: str, level: str) -> Optional[str]:
    compiler = _compiler()
    if compiler is None:
        return None
    out = os.path.join(tmp, f"libpsdtrace_device_host{level}.so")
    subprocess.run([compiler, level, "-std=gnu99", "-shared", "-fPIC", "-I", SOURCE_DIR,
                    os.path.join(SOURCE_DIR, "psdtrace_device.c"), os.path.join(SOURCE_DIR, "psdtrace_device_host.c"),
                    "-o", out], check=True, capture_output=True)
    return out


def _load(path: str):
    lib = ctypes.CDLL(path)
    lib.psdtrace_host_has_cycle_counter.restype = ctypes.c_int
    lib.psdtrace_host_bench_receive.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_void_p,
                                                ctypes.c_void_p]
    lib.psdtrace_host_bench_encode.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p]
    lib.psdtrace_host_receiver_size.restype = ctypes.c_size_t
    return lib


def _stream(seed: int = 1) -> bytes:
    """Frames of every type (host -> device ones mostly, telemetry up to 1 kB) and garbage."""
    rng = np.random.default_rng(seed)
    frames = []
    for sequence in range(200):
        kind = sequence % 8
        message: p.Message
        if kind == 0:
            message = p.Hello(host="psdtrace 0.1.0")
        elif kind == 1:
            message = p.Telemetry(device_time_us=sequence, encoder_counts=rng.integers(-1000, 1000, 3, dtype=np.int32),
                                  force_adc=rng.integers(-1000, 1000, 2, dtype=np.int32),
                                  psd=rng.integers(-2**15, 2**15, (122, 4), dtype=np.int16))
        elif kind == 2:
            message = p.Heartbeat(sender_time_us=sequence)
        elif kind == 3:
            message = p.Stop(reason=0)
        elif kind == 4:
            message = p.Error(code=1, text="x" * 300)
        else:
            message = p.Command(joint_velocity=rng.standard_normal(3), reference_sequence=sequence)
        frames.append(p.encode(message, sequence))
        if kind == 7:
            frames.append(bytes(rng.integers(0, 256, 64, dtype=np.uint8)) + b"\x00")
    return b"".join(frames)


def _cycles(lib, repetitions: int, encode_repetitions: int) -> dict:
    stream = _stream()
    scratch = np.zeros(len(stream), np.uint64)
    out = np.zeros(3, np.uint64)
    lib.psdtrace_host_bench_receive(stream, len(stream), repetitions, scratch.ctypes.data, out.ctypes.data)
    samples = np.zeros(encode_repetitions, np.uint64)
    sizes = np.zeros(2, np.uint64)
    lib.psdtrace_host_bench_encode(122, encode_repetitions, samples.ctypes.data, sizes.ctypes.data)
    best, median, p99 = (int(v) for v in np.percentile(samples, [0, 50, 99], method="lower"))
    return {
        "receive_cycles_per_byte": {"worst": int(out[0]), "mean": int(out[1]), "stream_bytes": len(stream),
                                    "worst_byte_is_delimiter": stream[int(out[2])] == 0},
        "encode_cycles_per_1kB_telemetry": {"best": best, "median": median, "p99": p99,
                                             "max_observed": int(samples.max()), "repetitions": encode_repetitions,
                                             "payload_bytes": int(sizes[1]), "frame_bytes": int(sizes[0]),
                                             "best_per_payload_byte": round(best / int(sizes[1]), 2)},
    }


def _cpu_model() -> Optional[str]:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            match = re.search(r"model name\s*:\s*(.*)", handle.read())
        return match.group(1).strip() if match else None
    except OSError:
        return None


def run(quick: bool = False) -> dict:
    repetitions = 20 if quick else 200
    encode_repetitions = 200 if quick else 5000
    result: dict = {"code_size": code_size(), "counter": "x86 TSC (rdtscp), reference cycles", "cpu": _cpu_model()}
    with tempfile.TemporaryDirectory() as tmp:
        builds = {}
        for level in ("-Os", "-O2"):
            try:
                path = _build_host_library(tmp, level)
            except subprocess.CalledProcessError as error:
                path = None
                result[f"build{level}"] = f"failed: {error.stderr.decode(errors='replace')[:200]}"
            if path:
                builds[level.lstrip("-")] = path
        if not builds:
            installed = os.path.join(SOURCE_DIR, "libpsdtrace_device_host.so")
            builds["installed_release"] = installed
        for name, path in builds.items():
            lib = _load(path)
            if not lib.psdtrace_host_has_cycle_counter():
                result[name] = {"error": "no cycle counter on this host (x86 only)"}
                continue
            result[name] = _cycles(lib, repetitions, encode_repetitions)
        result["context_bytes"] = _context_bytes(tmp)
    return result


def _context_bytes(tmp: str) -> Optional[dict]:
    """sizeof the caller-owned structs with the default macros (host ABI)."""
    compiler = _compiler()
    if compiler is None:
        return None
    source = os.path.join(tmp, "sizes.c")
    with open(source, "w", encoding="utf-8") as handle:
        handle.write('#include <stdio.h>\n#include "psdtrace_device.h"\nint main(void){printf("%u %u %u\\n",'
                     "(unsigned)sizeof(psdtrace_device),(unsigned)sizeof(psdtrace_receiver),"
                     "(unsigned)sizeof(psdtrace_writer));return 0;}\n")
    binary = os.path.join(tmp, "sizes")
    subprocess.run([compiler, "-std=c99", "-I", SOURCE_DIR, source, "-o", binary], check=True, capture_output=True)
    device, receiver, writer = (int(v) for v in subprocess.run([binary], capture_output=True, text=True,
                                                                check=True).stdout.split())
    return {"psdtrace_device": device, "psdtrace_receiver": receiver, "psdtrace_writer": writer}
