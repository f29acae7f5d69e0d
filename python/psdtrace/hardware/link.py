"""``SerialLink``: the host side of the wire protocol over a serial port (pyserial).

A reader thread reads whatever the port has, feeds a :class:`~psdtrace.hardware.protocol.FrameDecoder`
(which drops and counts garbage and resynchronises at the next 0x00), hands every valid frame's
wire bytes to the optional ``frame_sink`` (the crash-safe ``.psdlog``), and puts the frame into a
bounded queue. ``receive(timeout)`` takes the oldest frame from that queue.

Queue overflow (the consumer is slower than the device):

* ``overflow="drop_oldest"`` (default): the oldest queued frame is discarded and counted in
  ``queue_drops``; the reader never stalls, so the newest telemetry is always available to a
  control loop and the sink still logs every frame (it is called before queueing).
* ``overflow="block"``: the reader waits for room. Nothing is dropped in the queue, but bytes pile
  up in the OS/driver buffer; a pty or USB CDC device then sees back-pressure, a plain UART
  overruns and loses bytes (which then show up as COBS/CRC errors and sequence gaps).
"""

from __future__ import annotations

import collections
import errno
import os
import threading
import time
from typing import Callable, Deque, Optional

import serial

from psdtrace.errors import PsdtraceError
from psdtrace.hardware import protocol
from psdtrace.hardware.protocol import Frame, Message


class LinkError(PsdtraceError, RuntimeError):
    """Something is wrong with the serial link or the device at its other end."""


class PortNotFoundError(LinkError, FileNotFoundError):
    """The serial port does not exist."""


class PortOpenError(LinkError):
    """The serial port exists but cannot be opened (permissions, busy, not a tty)."""


class LinkLost(LinkError):
    """The port failed while in use (device unplugged, pty closed)."""


class LinkTimeout(LinkError, TimeoutError):
    """No expected answer within the time limit."""


class ProtocolMismatchError(LinkError, ValueError):
    """The device speaks another protocol version, or sends message types we do not know."""


class DeviceError(LinkError):
    """The device answered with an Error message."""

    def __init__(self, error: protocol.Error):
        code = getattr(error.code, "name", error.code)
        super().__init__(f"device error {code}: {error.text}")
        self.error = error


OVERFLOW_POLICIES = ("drop_oldest", "block")


def open_serial(port: str, baudrate: int = 1_000_000, timeout: float = 0.05) -> serial.Serial:
    """``serial.Serial(port)`` in raw 8N1 mode, with one clear exception when it cannot be opened."""
    if not os.path.exists(port) and "://" not in port:
        raise PortNotFoundError(f"serial port {port} does not exist")
    try:
        return serial.Serial(port, baudrate=baudrate, timeout=timeout, write_timeout=1.0, exclusive=True)
    except serial.SerialException as error:
        cause = error.__cause__ if isinstance(error.__cause__, OSError) else None
        number = getattr(error, "errno", None) or (cause.errno if cause else None)
        if number == errno.ENOENT:
            raise PortNotFoundError(f"serial port {port} does not exist") from None
        raise PortOpenError(f"cannot open serial port {port}: {error}") from None


class SerialLink:
    """Frames in and out of a serial port. Use as a context manager, or call :meth:`close`.

    ``port`` is a device path (``/dev/ttyACM0``, ``/dev/pts/3``) or an already open
    ``serial.Serial``-like object (``read``, ``write``, ``in_waiting``, ``close``); ``frame_sink``
    is called from the reader thread with the wire bytes of each valid frame, in arrival order;
    ``sent_sink`` with the wire bytes of each frame sent, after it was written (a second
    ``.psdlog`` opened with ``direction=TO_DEVICE`` records the commands).
    """

    def __init__(
        self,
        port,
        *,
        baudrate: int = 1_000_000,
        queue_size: int = 4096,
        overflow: str = "drop_oldest",
        read_timeout: float = 0.02,
        max_read: int = 65536,
        frame_sink: Optional[Callable[[bytes], None]] = None,
        sent_sink: Optional[Callable[[bytes], None]] = None,
    ):
        if overflow not in OVERFLOW_POLICIES:
            raise ValueError(f"overflow must be one of {OVERFLOW_POLICIES} (got {overflow!r})")
        if int(queue_size) < 1:
            raise ValueError(f"queue_size must be >= 1 (got {queue_size})")
        if not read_timeout > 0:
            raise ValueError(f"read_timeout must be > 0 s (got {read_timeout})")
        self.queue_size = int(queue_size)
        self.overflow = overflow
        self.max_read = int(max_read)
        self.frame_sink = frame_sink
        self.sent_sink = sent_sink
        if isinstance(port, str):
            self.port_name = port
            self._serial = open_serial(port, baudrate, read_timeout)
        else:
            self.port_name = getattr(port, "port", None) or repr(port)
            self._serial = port
        self.decoder = protocol.FrameDecoder()
        self._queue: Deque[Frame] = collections.deque()
        self._condition = threading.Condition()
        self._write_lock = threading.Lock()
        self._closing = threading.Event()
        self._failure: Optional[BaseException] = None
        self._send_sequence = 0
        self.frames_sent = 0
        self.bytes_sent = 0
        self.queue_drops = 0
        self.sink_errors = 0
        self.reader_cpu_time = 0.0  # [s] CPU time of the reader thread (time.thread_time)
        self.reader_wakeups = 0
        self._reader = threading.Thread(target=self._read_loop, name=f"SerialLink({self.port_name})", daemon=True)
        self._reader.start()

    # -- context manager ---------------------------------------------------------------------

    def __enter__(self) -> "SerialLink":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- reader thread -----------------------------------------------------------------------

    def _read_loop(self) -> None:
        start_cpu = time.thread_time()
        port = self._serial
        decoder = self.decoder
        try:
            while not self._closing.is_set():
                waiting = port.in_waiting
                data = port.read(min(max(1, waiting), self.max_read))
                self.reader_wakeups += 1
                if data:
                    frames = decoder.feed(data)
                    if frames:
                        self._deliver(frames)
                self.reader_cpu_time = time.thread_time() - start_cpu
        except Exception as error:  # the port failed underneath us
            if not self._closing.is_set():
                self._failure = error
        finally:
            self.reader_cpu_time = time.thread_time() - start_cpu
            with self._condition:
                self._condition.notify_all()

    def _deliver(self, frames) -> None:
        sink = self.frame_sink
        if sink is not None:
            for frame in frames:
                try:
                    sink(frame.wire)
                except Exception:
                    self.sink_errors += 1
        with self._condition:
            for frame in frames:
                if len(self._queue) >= self.queue_size:
                    if self.overflow == "drop_oldest":
                        self._queue.popleft()
                        self.queue_drops += 1
                    else:
                        self._condition.notify_all()  # wake the consumer before waiting for room
                        while len(self._queue) >= self.queue_size and not self._closing.is_set():
                            self._condition.wait(0.1)
                        if self._closing.is_set():
                            return
                self._queue.append(frame)
            self._condition.notify_all()

    # -- public API --------------------------------------------------------------------------

    @property
    def is_open(self) -> bool:
        return not self._closing.is_set() and self._failure is None

    def _check(self) -> None:
        if self._failure is not None:
            raise LinkLost(f"serial link {self.port_name} lost: {self._failure}")
        if self._closing.is_set():
            raise LinkError(f"serial link {self.port_name} is closed")

    def send(self, message: Message) -> int:
        """Encode and write ``message``; returns the sequence number it was sent with."""
        self._check()
        with self._write_lock:
            sequence = self._send_sequence
            wire = protocol.encode(message, sequence)
            try:
                self._serial.write(wire)
            except (serial.SerialException, OSError) as error:
                self._failure = error
                raise LinkLost(f"serial link {self.port_name} lost while writing: {error}") from None
            self._send_sequence = (sequence + 1) & 0xFFFFFFFF
            self.frames_sent += 1
            self.bytes_sent += len(wire)
            if self.sent_sink is not None:
                try:
                    self.sent_sink(wire)
                except Exception:
                    self.sink_errors += 1
        return sequence

    def receive(self, timeout: Optional[float] = None) -> Optional[Frame]:
        """The oldest received frame, waiting up to ``timeout`` seconds (None: forever).

        Returns None on timeout; raises :class:`LinkLost` if the port failed and nothing is queued.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._condition:
            while not self._queue:
                if self._failure is not None or self._closing.is_set():
                    self._check()
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return None
                self._condition.wait(remaining if remaining is not None else 0.5)
            frame = self._queue.popleft()
            if self.overflow == "block":
                self._condition.notify_all()
            return frame

    def receive_latest(self, timeout: Optional[float] = None) -> Optional[Frame]:
        """The newest queued frame, discarding (not counting) older ones; waits like :meth:`receive`."""
        frame = self.receive(timeout)
        if frame is None:
            return None
        with self._condition:
            if self._queue:
                frame = self._queue.pop()
                self._queue.clear()
                self._condition.notify_all()
        return frame

    def expect(self, message_type, timeout: float) -> Frame:
        """The next frame holding a ``message_type`` (a class or a tuple of them), skipping others; raises on an Error message,
        on a foreign protocol version, or :class:`LinkTimeout`."""
        deadline = time.monotonic() + timeout
        while True:
            frame = self.receive(max(0.0, deadline - time.monotonic()))
            if frame is None:
                self._raise_mismatch()
                kinds = message_type if isinstance(message_type, tuple) else (message_type,)
                names = " or ".join(kind.__name__ for kind in kinds)
                raise LinkTimeout(f"no {names} from {self.port_name} within {timeout:g} s")
            if isinstance(frame.message, message_type):
                return frame
            if isinstance(frame.message, protocol.Error):
                raise DeviceError(frame.message)

    def _raise_mismatch(self) -> None:
        stats = self.decoder.stats
        if stats.last_bad_version is not None:
            raise ProtocolMismatchError(
                f"device on {self.port_name} speaks protocol version {stats.last_bad_version}; "
                f"psdtrace speaks version {protocol.PROTOCOL_VERSION}")
        if stats.last_unknown_type is not None:
            raise ProtocolMismatchError(
                f"device on {self.port_name} sent message type 0x{stats.last_unknown_type:02x}, "
                f"unknown to protocol version {protocol.PROTOCOL_VERSION}")

    def hello(self, timeout: float = 1.0, host: str = "psdtrace") -> protocol.Info:
        """Send Hello and return the device's Info. Clear errors for a silent device, another
        protocol version or an unknown message type."""
        self.send(protocol.Hello(host=host))
        return self.expect(protocol.Info, timeout).message  # type: ignore[return-value]

    def stats(self) -> dict:
        """Counters: the decoder's (frames, bytes, cobs/crc/length errors, sequence gaps, ...) and
        the link's (frames_sent, bytes_sent, queue_drops, queued, reader_cpu_time [s], ...)."""
        values = self.decoder.stats.as_dict()
        values.update(
            frames_sent=self.frames_sent, bytes_sent=self.bytes_sent, queue_drops=self.queue_drops,
            queued=len(self._queue), sink_errors=self.sink_errors, reader_cpu_time=self.reader_cpu_time,
            reader_wakeups=self.reader_wakeups, pending_bytes=self.decoder.pending_bytes,
        )
        return values

    def close(self) -> None:
        """Stop the reader thread and close the port (idempotent)."""
        if self._closing.is_set():
            return
        self._closing.set()
        with self._condition:
            self._condition.notify_all()
        cancel = getattr(self._serial, "cancel_read", None)
        if cancel is not None:
            try:
                cancel()
            except Exception:
                pass
        self._reader.join(timeout=2.0)
        try:
            self._serial.close()
        except Exception:
            pass
