"""Shared pieces of the hardware tests: sample messages, a fault injector, a pty pair."""

from __future__ import annotations

import os
import threading
import tty
from typing import List, Set, Tuple

import numpy as np

from psdtrace.hardware import protocol as p
from psdtrace.hardware.emulator import DeviceEmulator, EmulatorOptions, FdTransport, Plant, PtyEndpoint
from psdtrace.hardware.link import SerialLink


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
            psd_samples_per_slot=int(rng.integers(1, 10000)), led_modulation_frequency=float(rng.uniform(0, 1e5)),
        ),
        p.Telemetry(
            device_time_us=int(rng.integers(0, 2**62)), encoder_counts=rng.integers(-2**31, 2**31, 3, dtype=np.int32),
            force_adc=rng.integers(-2**23, 2**23, 2, dtype=np.int32), psd=rng.integers(-2**15, 2**15, (10, 4), dtype=np.int16),
            led_slot=int(rng.integers(2)), status=int(rng.integers(16)), psd_first_sample=int(rng.integers(0, 2**63)),
        ),
        p.Telemetry(
            device_time_us=int(rng.integers(0, 2**62)), encoder_counts=rng.integers(-2**31, 2**31, 3, dtype=np.int32),
            force_adc=rng.integers(-2**23, 2**23, 2, dtype=np.int32), psd=rng.standard_normal((5, 4)).astype(np.float32),
            led_slot=1,
        ),
        p.Command(joint_velocity=rng.standard_normal(3), led_enable_mask=int(rng.integers(4)),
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


class EmulatedDevice:
    """``plant`` served by the DeviceEmulator on a pty, in a thread: ``device.path`` is the port
    (``with`` stops and closes it). ``options``: EmulatorOptions fields (``lockstep=True``, ...)."""

    def __init__(self, plant, **options):
        self.plant = plant
        self.endpoint = PtyEndpoint()
        self.path = self.endpoint.path
        self.emulator = DeviceEmulator(plant, FdTransport(self.endpoint.master_fd), EmulatorOptions(**options))
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    @classmethod
    def of_config(cls, config, workpiece: bool = True, **options) -> EmulatedDevice:
        """The C++ simulated plant of a simulation config (``workpiece=False``: no contour)."""
        from psdtrace.hardware.sim_plant import SimulatedPlant

        return cls(SimulatedPlant(config, workpiece=workpiece), **options)

    def _serve(self):
        try:
            self.emulator.serve()
        except OSError:  # the port vanished under it
            pass

    def close(self):
        self.emulator.stop()
        self.thread.join(5.0)
        self.endpoint.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def wait_until(condition, timeout: float = 10.0) -> bool:
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return condition()


# ---------------------------------------------------------------------------------------------
# a fake plant (for the emulator's tests only; the product's plant is the C++ sim area)


CONTROL_RATE = 200.0  # Hz: slow enough for a loaded test machine, the logic is the same


class RecordingPlant(Plant):
    """Integrates the joint rates into encoder counts; force ADC from ``force(step)``; records
    every step's rates."""

    def __init__(self, force=lambda step: 0):
        self.rates = []
        self.leds = []
        self.force = force
        self.counts = np.zeros(3)

    def info(self):
        return p.Info(device_id="fake-plant", firmware_version="test", encoder_counts_per_revolution=[1000, 1000, 1000],
                      force_channel_count=2, psd_samples_per_telemetry=4, control_rate=CONTROL_RATE, psd_sample_rate=800.0)

    def step(self, joint_rate_commands):
        self.rates.append(np.array(joint_rate_commands, np.float64))
        self.counts += np.asarray(joint_rate_commands, float) / CONTROL_RATE * 1000 / (2 * np.pi)
        step = len(self.rates) - 1
        return p.Telemetry(device_time_us=int(step * 1e6 / CONTROL_RATE), encoder_counts=self.counts.astype(np.int32),
                           force_adc=[self.force(step), -self.force(step)], psd=np.full((4, 4), step % 100, np.int16))

    def set_led_enable_mask(self, mask):
        self.leds.append(mask)


class Running(EmulatedDevice):
    """An emulator serving ``plant`` on a pty in a thread, and a SerialLink to it."""

    def __init__(self, plant, link_options=None, **options):
        super().__init__(plant, **options)
        self.link = SerialLink(self.path, **(link_options or {}))

    def stop(self):
        self.link.close()
        self.close()

    def __exit__(self, *exc):
        self.stop()


class FaultyRelay:
    """A noisy cable: relays bytes between the device pty at ``upstream_path`` and a new pty for
    the host (``path``), flipping, dropping and inserting bytes at ``rate`` per byte each, both
    ways, once ``enabled``."""

    def __init__(self, upstream_path: str, rate: float, seed: int = 0):
        import termios

        self.rate = rate
        self.enabled = False
        self.faults = 0
        self.rng = np.random.default_rng(seed)
        self.upstream = os.open(upstream_path, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(self.upstream, termios.TCSANOW)
        self.host = Pty()
        self.path = self.host.path
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _corrupt(self, data: bytes) -> bytes:
        if not self.enabled:
            return data
        out = bytearray()
        u = self.rng.random((len(data), 3))
        for byte, (flip, drop, insert) in zip(data, u):
            if insert < self.rate:
                out += bytes(self.rng.integers(0, 256, int(self.rng.integers(1, 6)), dtype=np.uint8))
                self.faults += 1
            if drop < self.rate:
                self.faults += 1
                continue
            if flip < self.rate:
                byte ^= int(self.rng.integers(1, 256))
                self.faults += 1
            out.append(byte)
        return bytes(out)

    def _loop(self):
        import select

        ends = {self.upstream: self.host.device_fd, self.host.device_fd: self.upstream}
        while not self._stop.is_set():
            ready, _, _ = select.select(list(ends), [], [], 0.02)
            for fd in ready:
                try:
                    data = os.read(fd, 65536)
                    view = memoryview(self._corrupt(data))
                    while view:
                        view = view[os.write(ends[fd], view):]
                except OSError:
                    pass

    def close(self):
        self._stop.set()
        self._thread.join(2.0)
        os.close(self.upstream)
        self.host.close()
