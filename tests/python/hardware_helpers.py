"""Shared pieces of the hardware tests: sample messages, a fault injector, a pty pair."""

from __future__ import annotations

import os
import tty
from typing import List, Set, Tuple

import numpy as np

from psdtrace.hardware import protocol as p


def sample_messages(rng: np.random.Generator) -> List[p._Message]:
    """One message of every type (two telemetry formats), with random contents."""
    return [
        p.Hello(host="psdtrace test"),
        p.Info(
            device_id="unit-" + str(int(rng.integers(1000))), firmware_version="1.2.3",
            encoder_counts_per_revolution=rng.integers(1, 2**31, 3, dtype=np.uint32),
            force_channel_count=2, psd_channel_count=4, led_slot_count=2,
            psd_format=p.PsdFormat.RAW_INT16, psd_adc_bits=16, force_adc_bits=24,
            psd_samples_per_telemetry=10, control_rate=1000.0, psd_sample_rate=float(rng.uniform(1e3, 1e6)),
        ),
        p.Telemetry(
            device_time_us=int(rng.integers(0, 2**62)), encoder_counts=rng.integers(-2**31, 2**31, 3, dtype=np.int32),
            force_adc=rng.integers(-2**23, 2**23, 2, dtype=np.int32), psd=rng.integers(-2**15, 2**15, (10, 4), dtype=np.int16),
            led_slot=int(rng.integers(2)), status=int(rng.integers(16)),
        ),
        p.Telemetry(
            device_time_us=int(rng.integers(0, 2**62)), encoder_counts=rng.integers(-2**31, 2**31, 3, dtype=np.int32),
            force_adc=rng.integers(-2**23, 2**23, 2, dtype=np.int32), psd=rng.standard_normal((5, 4)).astype(np.float32),
            led_slot=1,
        ),
        p.Command(joint_velocity=rng.standard_normal(3).astype(np.float32), led_enable_mask=int(rng.integers(4)),
                  reference_sequence=int(rng.integers(2**32))),
        p.Stop(reason=p.StopReason.FORCE_LIMIT),
        p.Heartbeat(sender_time_us=int(rng.integers(0, 2**63))),
        p.Error(code=p.ErrorCode.BAD_COMMAND, text="joint count 2, device has 3 — ü"),
    ]


def telemetry(rng: np.random.Generator, rows: int = 10) -> p.Telemetry:
    return p.Telemetry(
        device_time_us=int(rng.integers(0, 2**40)), encoder_counts=rng.integers(-2**20, 2**20, 3, dtype=np.int32),
        force_adc=rng.integers(-2**23, 2**23, 2, dtype=np.int32), psd=rng.integers(-2**15, 2**15, (rows, 4), dtype=np.int16),
    )


def inject_faults(frames: List[bytes], rate: float, rng: np.random.Generator) -> Tuple[bytes, Set[int]]:
    """Concatenate ``frames`` with faults at ``rate`` per byte of each kind: byte flips, dropped
    bytes, inserted garbage (1-8 non-zero bytes) and truncation (the rest of a frame cut off).

    Returns the stream and the indices of the frames a fault touched. A fault on a frame's
    0x00 delimiter (flip or drop) merges it with the next frame, so it touches both.
    """
    out = bytearray()
    touched: Set[int] = set()
    for index, wire in enumerate(frames):
        last = len(wire) - 1
        position = 0
        while position <= last:
            byte = wire[position]
            u = rng.random(4)
            if u[2] < rate:  # garbage inserted before this byte
                out += bytes(rng.integers(1, 256, int(rng.integers(1, 9)), dtype=np.uint8))
                touched.add(index)
            if position < last and u[3] < rate:  # truncated: the rest of the frame never arrives
                touched.add(index)
                position = last
                continue
            if u[0] < rate:  # flipped to another value
                out.append(int(byte ^ int(rng.integers(1, 256))))
                touched.add(index)
                if position == last:
                    touched.add(index + 1)
            elif u[1] < rate:  # dropped
                touched.add(index)
                if position == last:
                    touched.add(index + 1)
            else:
                out.append(byte)
            position += 1
    return bytes(out), {i for i in touched if i < len(frames)}


class Pty:
    """A pty pair in raw mode: ``device_fd`` is the master (the device end), ``path`` the slave
    tty the host opens with pyserial. The slave fd stays open for the pair's lifetime."""

    def __init__(self):
        self.device_fd, self.slave_fd = os.openpty()
        tty.setraw(self.slave_fd)
        tty.setraw(self.device_fd)
        self.path = os.ttyname(self.slave_fd)

    def close(self):
        for fd in (self.device_fd, self.slave_fd):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class DeviceSide:
    """The device end of a :class:`Pty` in a thread: decodes what the host sends into
    ``received`` and answers through ``handler(frame) -> [messages]`` (if given)."""

    def __init__(self, fd: int, handler=None):
        import threading

        self.fd = fd
        self.handler = handler
        self.decoder = p.FrameDecoder()
        self.received: List[p.Frame] = []
        self.sequence = 0
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self):
        import select

        while not self._stop.is_set():
            ready, _, _ = select.select([self.fd], [], [], 0.02)
            if not ready:
                continue
            try:
                data = os.read(self.fd, 65536)
            except OSError:
                return
            for frame in self.decoder.feed(data):
                self.received.append(frame)
                if self.handler is not None:
                    for message in self.handler(frame) or ():
                        self.send(message)

    def send(self, message, sequence=None):
        with self._lock:
            if sequence is None:
                sequence, self.sequence = self.sequence, self.sequence + 1
            self.write(p.encode(message, sequence))

    def write(self, data: bytes):
        view = memoryview(data)
        while view:
            written = os.write(self.fd, view)
            view = view[written:]

    def stop(self):
        self._stop.set()
        self._thread.join(2.0)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def wait_until(condition, timeout: float = 10.0) -> bool:
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return condition()
