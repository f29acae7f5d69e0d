"""The device side of the wire protocol, served on a pty or a serial port, in front of a plant.

:class:`DeviceEmulator` behaves as the firmware of a device would (``docs/protocol.md``,
"Session"): it answers hello with the plant's info, streams telemetry at the control rate once a
host said hello, applies each command's joint-velocity set-points to the plant, and keeps two
device-side safeties:

* **watchdog**: a tick that finds no command (or heartbeat) for ``watchdog_periods`` consecutive
  control periods stops the motors (zero set-points), sets status bit ``WATCHDOG_STOPPED`` and
  sends ``Stop(WATCHDOG)``. With the default 2, the last command received drives the plant for
  at most two control periods. The next command re-enables the motors (the link came back).
* **force hard limit**: a telemetry frame with ``|force_adc|`` above ``force_limit_adc`` on any
  channel stops the motors, sets ``FORCE_LIMIT_STOPPED`` and sends ``Stop(FORCE_LIMIT)``. This is
  latched: commands do not re-enable the motors until a new hello starts a new session.

A host ``Stop`` stops the motors, is confirmed with ``Stop(HOST_REQUEST)`` and ends the session
(no more telemetry until the next hello). Time is counted in control periods (ticks) of the
emulator's own clock; a tick more than one period late is not made up (``overruns`` counts them),
so plant time and device time stay one period per tick. With ``lockstep`` a period starts only
when the command answering the previous telemetry has arrived (the clock is not used): a run
over the link then reproduces the in-process closed loop tick for tick.

The plant is any object with ``info() -> Info`` and ``step(joint_rate_commands) -> Telemetry``
(optionally ``set_led_enable_mask(mask)``): the C++ simulated plant of the ``sim`` area plugs in
here. The emulator overwrites the ``status`` bits of the telemetry it sends.
"""

from __future__ import annotations

import abc
import errno
import os
import select
import sys
import threading
import time
import tty
from dataclasses import dataclass
from typing import List, Optional, TextIO

import numpy as np

from psdtrace import _core
from psdtrace.hardware import protocol as p
from psdtrace.hardware.protocol import TelemetryStatus


class Plant(abc.ABC):
    """What the emulator serves: the robot, the world and the sensors, stepped one control
    period at a time."""

    @abc.abstractmethod
    def info(self) -> p.Info:
        """Identity, channel counts, rates, encoder counts per revolution."""

    @abc.abstractmethod
    def step(self, joint_rate_commands: np.ndarray) -> p.Telemetry:
        """Advance one control period with these joint rates [rad/s]; the measurements."""

    def set_led_enable_mask(self, mask: int) -> None:  # noqa: B027 - optional
        """The LEDs the host asked for (bit k: LED slot k)."""


@dataclass
class EmulatorOptions:
    watchdog_periods: int = _core.SerialOptions().watchdog_periods  #: control periods without a command before the motors stop [periods]
    force_limit_adc: Optional[int] = None  #: |force ADC| above this stops the motors, latched [counts]; None: off
    max_pending_bytes: int = 1 << 16  #: unsent output beyond this: telemetry frames are dropped [bytes]
    #: Lockstep: the next control period starts when the command answering the last telemetry
    #: arrives, not on the clock, so a run over the link reproduces the in-process one exactly.
    lockstep: bool = False
    lockstep_timeout: float = 1.0  #: lockstep: no answer for this long stops the motors (watchdog) [s]

    def __post_init__(self):
        if int(self.watchdog_periods) < 1:
            raise ValueError(f"watchdog_periods must be >= 1 (got {self.watchdog_periods})")
        if self.force_limit_adc is not None and int(self.force_limit_adc) < 0:
            raise ValueError(f"force_limit_adc must be >= 0 or None (got {self.force_limit_adc})")
        if int(self.max_pending_bytes) < 1:
            raise ValueError(f"max_pending_bytes must be >= 1 (got {self.max_pending_bytes})")
        if not self.lockstep_timeout > 0:
            raise ValueError(f"lockstep_timeout must be > 0 s (got {self.lockstep_timeout})")


class FdTransport:
    """Non-blocking bytes over a file descriptor (a pty master)."""

    def __init__(self, fd: int):
        self.fd = fd
        os.set_blocking(fd, False)

    def wait_readable(self, timeout: float) -> bool:
        ready, _, _ = select.select([self.fd], [], [], max(0.0, timeout))
        return bool(ready)

    def read(self) -> bytes:
        try:
            return os.read(self.fd, 65536)
        except BlockingIOError:
            return b""
        except OSError as error:
            if error.errno == errno.EIO:  # nobody on the other end
                return b""
            raise

    def write(self, data: bytes) -> int:
        try:
            return os.write(self.fd, data)
        except (BlockingIOError, InterruptedError):
            return 0


class SerialTransport:
    """The same over a pyserial port (``psdtrace emulate --port DEV``)."""

    def __init__(self, port):
        self.port = port
        self.port.timeout = 0
        self.port.write_timeout = 0

    def wait_readable(self, timeout: float) -> bool:
        if self.port.in_waiting:
            return True
        self.port.timeout = max(0.0, timeout)
        byte = self.port.read(1)
        self.port.timeout = 0
        self._first = byte
        return bool(byte)

    _first = b""

    def read(self) -> bytes:
        data, self._first = self._first + self.port.read(self.port.in_waiting or 0), b""
        return data

    def write(self, data: bytes) -> int:
        try:
            return self.port.write(data) or 0
        except Exception:  # write timeout 0: nothing could be written
            return 0


class DeviceEmulator:
    """Serves ``plant`` over ``transport`` until :meth:`stop` (see the module docstring)."""

    def __init__(self, plant: Plant, transport, options: Optional[EmulatorOptions] = None):
        self.plant = plant
        self.transport = transport
        self.options = options or EmulatorOptions()
        self.device_info = plant.info()
        if not self.device_info.control_rate > 0:
            raise ValueError(f"plant info control_rate must be > 0 Hz (got {self.device_info.control_rate})")
        self.period = 1.0 / self.device_info.control_rate
        self.decoder = p.FrameDecoder()
        self._stop = threading.Event()
        self._pending = b""
        self._sequence = 0
        self._rates = np.zeros(self.device_info.joint_count, np.float64)
        self._fresh_command = False
        self._last_telemetry_sequence: Optional[int] = None  # lockstep: the telemetry awaiting its command
        self._answered = False  # lockstep: that command arrived
        self.session = False  # a host said hello and has not stopped
        self.motors_enabled = False
        self.status = TelemetryStatus(0)
        self.ticks = 0  # control periods elapsed
        self.steps = 0  # plant steps taken (ticks during a session)
        self.missed_periods = 0
        self.last_command_step: Optional[int] = None  # index of the plant step that first applied the last command
        self.overruns = 0
        self.max_lateness = 0.0  # [s] the latest a tick ran after its deadline
        self.telemetry_dropped = 0
        self.commands_received = 0
        self.rejected_commands = 0
        self._bad_versions_answered = 0

    # -- output ------------------------------------------------------------------------------

    def _flush(self) -> None:
        while self._pending:
            written = self.transport.write(self._pending)
            if not written:
                return
            self._pending = self._pending[written:]

    def send(self, message: p.Message, droppable: bool = False) -> None:
        if droppable and len(self._pending) > self.options.max_pending_bytes:
            self.telemetry_dropped += 1  # whole frames only: the stream stays decodable
            return
        self._pending += p.encode(message, self._sequence)
        self._sequence = (self._sequence + 1) & 0xFFFFFFFF
        self._flush()

    # -- input -------------------------------------------------------------------------------

    def _handle(self, frame: p.Frame) -> None:
        message = frame.message
        if isinstance(message, p.Hello):
            self.session = True
            self._last_telemetry_sequence = None
            self.missed_periods = 0
            self.status &= ~(TelemetryStatus.FORCE_LIMIT_STOPPED | TelemetryStatus.HOST_STOPPED | TelemetryStatus.WATCHDOG_STOPPED)
            self.send(self.device_info)
        elif isinstance(message, p.Command):
            if message.joint_velocity.shape[0] != self.device_info.joint_count:
                self.rejected_commands += 1
                self.send(p.Error(p.ErrorCode.BAD_COMMAND, f"command has {message.joint_velocity.shape[0]} joints, device has {self.device_info.joint_count}"))
                return
            self.commands_received += 1
            self._rates = np.array(message.joint_velocity, np.float64)
            self._fresh_command = True
            if message.reference_sequence == self._last_telemetry_sequence:
                self._answered = True
            setter = getattr(self.plant, "set_led_enable_mask", None)
            if setter is not None:
                setter(int(message.led_enable_mask))
        elif isinstance(message, p.Heartbeat):
            self._fresh_command = True
        elif isinstance(message, p.Stop):
            self.session = False  # before the confirmation goes out
            self._stop_motors(TelemetryStatus.HOST_STOPPED, p.StopReason.HOST_REQUEST)

    def _read_input(self) -> None:
        data = self.transport.read()
        if not data:
            return
        for frame in self.decoder.feed(data):
            self._handle(frame)
        stats = self.decoder.stats
        if stats.bad_versions > self._bad_versions_answered:  # say so, in our version
            self._bad_versions_answered = stats.bad_versions
            self.send(p.Error(p.ErrorCode.BAD_VERSION, f"this device speaks protocol version {p.PROTOCOL_VERSION} (got {stats.last_bad_version})"))

    # -- control period ----------------------------------------------------------------------

    def _stop_motors(self, why: TelemetryStatus, reason: p.StopReason) -> None:
        self.motors_enabled = False
        self._rates = np.zeros_like(self._rates)
        self.status = (self.status & ~TelemetryStatus.MOTORS_ENABLED) | why
        self.send(p.Stop(reason))

    def tick(self) -> None:
        """One control period: watchdog, plant step with the current set-points, force limit,
        telemetry out (only during a session)."""
        self.ticks += 1
        if not self.session:
            return
        latched = bool(self.status & TelemetryStatus.FORCE_LIMIT_STOPPED)
        if self._fresh_command:
            self._fresh_command = False
            self.missed_periods = 0
            self.last_command_step = self.steps
            if not latched and not self.motors_enabled:
                self.motors_enabled = True
                self.status = (self.status & ~(TelemetryStatus.WATCHDOG_STOPPED | TelemetryStatus.HOST_STOPPED)) | TelemetryStatus.MOTORS_ENABLED
        else:
            self.missed_periods += 1
            if self.motors_enabled and self.missed_periods >= self.options.watchdog_periods:
                self._stop_motors(TelemetryStatus.WATCHDOG_STOPPED, p.StopReason.WATCHDOG)
        rates = self._rates if self.motors_enabled else np.zeros_like(self._rates)
        telemetry = self.plant.step(rates)
        self.steps += 1
        limit = self.options.force_limit_adc
        if limit is not None and telemetry.force_adc.size and int(np.max(np.abs(telemetry.force_adc.astype(np.int64)))) > limit:
            if not self.status & TelemetryStatus.FORCE_LIMIT_STOPPED:
                self._stop_motors(TelemetryStatus.FORCE_LIMIT_STOPPED, p.StopReason.FORCE_LIMIT)
        telemetry.status = int(self.status)
        self._last_telemetry_sequence = self._sequence
        self._answered = False
        self.send(telemetry, droppable=not self.options.lockstep)

    def serve(self) -> None:
        """Run control periods at the plant's control rate (or in lockstep) until :meth:`stop`."""
        if self.options.lockstep:
            self._serve_lockstep()
            return
        deadline = time.monotonic() + self.period
        while not self._stop.is_set():
            while True:
                self._flush()
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                if self.transport.wait_readable(min(remaining, 0.05)):
                    self._read_input()
            self._read_input()
            self.max_lateness = max(self.max_lateness, time.monotonic() - deadline)
            self.tick()
            deadline += self.period
            if time.monotonic() - deadline > self.period:  # more than a period late: do not burst
                self.overruns += 1
                deadline = time.monotonic() + self.period

    def _serve_lockstep(self) -> None:
        waiting_since = time.monotonic()
        while not self._stop.is_set():
            self._flush()
            if self.transport.wait_readable(0.05):
                self._read_input()
            if not self.session:
                waiting_since = time.monotonic()
                continue
            first = self._last_telemetry_sequence is None  # the first period of a session
            timed_out = time.monotonic() - waiting_since > self.options.lockstep_timeout
            if first or self._answered or timed_out:
                if timed_out and not self._answered and self.motors_enabled:
                    self._stop_motors(TelemetryStatus.WATCHDOG_STOPPED, p.StopReason.WATCHDOG)
                self.tick()
                waiting_since = time.monotonic()

    def stop(self) -> None:
        self._stop.set()


class PtyEndpoint:
    """A pty for the emulator: it serves the master; a host opens ``path`` (the slave). The slave
    fd is kept open so the pty lives while hosts come and go."""

    def __init__(self):
        self.master_fd, self.slave_fd = os.openpty()
        tty.setraw(self.master_fd)
        tty.setraw(self.slave_fd)
        self.path = os.ttyname(self.slave_fd)

    def close(self) -> None:
        for fd in (self.master_fd, self.slave_fd):
            try:
                os.close(fd)
            except OSError:
                pass


def serve_pty(plant: Plant, options: Optional[EmulatorOptions] = None, out: TextIO = sys.stdout,
              started: Optional[threading.Event] = None, emulators: Optional[List[DeviceEmulator]] = None) -> None:
    """``psdtrace emulate --pty``: print the pty path on the first line of ``out``, then serve
    ``plant`` until interrupted (or until the emulator appended to ``emulators`` is stopped)."""
    endpoint = PtyEndpoint()
    try:
        emulator = DeviceEmulator(plant, FdTransport(endpoint.master_fd), options)
        if emulators is not None:
            emulators.append(emulator)
        print(endpoint.path, file=out, flush=True)
        if started is not None:
            started.set()
        try:
            emulator.serve()
        except KeyboardInterrupt:
            pass
    finally:
        endpoint.close()


def serve_port(plant: Plant, port: str, options: Optional[EmulatorOptions] = None, baudrate: int = 1_000_000,
               emulators: Optional[List[DeviceEmulator]] = None, out: Optional[TextIO] = None) -> None:
    """``psdtrace emulate --port DEV``: serve ``plant`` on a serial port until interrupted
    (``out``, if given, gets a line once the port is open)."""
    from psdtrace.hardware.link import open_serial

    serial_port = open_serial(port, baudrate=baudrate, timeout=0)
    if out is not None:
        print(f"serving {port}", file=out, flush=True)
    try:
        emulator = DeviceEmulator(plant, SerialTransport(serial_port), options)
        if emulators is not None:
            emulators.append(emulator)
        try:
            emulator.serve()
        except KeyboardInterrupt:
            pass
    finally:
        serial_port.close()
