"""The host side of an experiment over the link: hello, one controller call per telemetry frame
at the device's control rate, then stop — and a safe stop on every way out.

``run_session(link, controller)`` is what ``psdtrace run`` drives: the controller is the
follower (or anything) adapted to ``controller(frame) -> Command | None``; None means finished.
Every way the loop ends sends a Stop to the device and returns a :class:`SessionResult` whose
``reason`` says why:

=====================  ===========================================================================
``FINISHED``           the controller returned None
``USER_INTERRUPT``     Ctrl-C (KeyboardInterrupt) anywhere in the loop, including inside the controller
``FORCE_LIMIT``        a telemetry force ADC value beyond ``force_limit_adc`` (host side), or the
                       device reported its own force stop
``LINK_LOST``          no telemetry for ``telemetry_timeout`` seconds, or the port failed
``DEVICE_FAULT``       the device sent an Error, or stopped for a reason the host did not ask for,
                       or sent a frame the controller cannot take (:class:`MalformedFrame`)
=====================  ===========================================================================

Any other exception inside the loop (a bug in the controller, a failing frame sink) also ends
it with a Stop: ``reason`` is ``HOST_REQUEST`` and ``error`` holds the one-line exception; the
exception does not propagate, so the caller keeps and converts the raw log.

A device watchdog stop (the host was late) is counted and, with ``continue_after_watchdog``,
the loop goes on: the next command restarts the motors. The raw log (``frame_sink`` of the
link, a :class:`~psdtrace.hardware.psdlog.PsdLogWriter`) has every frame received up to the end,
whatever the reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from psdtrace import _core
from psdtrace.errors import PsdtraceError
from psdtrace.hardware import protocol as p
from psdtrace.hardware.link import LinkError, LinkLost, SerialLink
from psdtrace.hardware.protocol import StopReason, TelemetryStatus


class MalformedFrame(PsdtraceError, ValueError):
    """A CRC-valid frame whose contents do not match what the device announced (a telemetry frame
    with another channel count than its Info, a non-finite value): a device fault."""


@dataclass
class SessionOptions:
    # The link's timeouts default to the C++ SerialOptions (a robot description's [serial]).
    hello_timeout: float = _core.SerialOptions().hello_timeout  #: time for the device to answer hello [s]
    telemetry_timeout: float = _core.SerialOptions().telemetry_timeout  #: no telemetry for this long: link lost [s] (the device watchdog has stopped the motors long before)
    stop_timeout: float = 0.5  #: time for the device to confirm the final stop [s]
    force_limit_adc: Optional[int] = None  #: host-side force stop on |force ADC| above this [counts]; None: off
    continue_after_watchdog: bool = True  #: go on after a device watchdog stop (the next command restarts)
    max_duration: Optional[float] = None  #: stop (FINISHED) after this long [s]; None: no limit

    def __post_init__(self):
        for name in ("hello_timeout", "telemetry_timeout", "stop_timeout"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0 (got {getattr(self, name)})")
        if self.force_limit_adc is not None and int(self.force_limit_adc) < 0:
            raise ValueError(f"force_limit_adc must be >= 0 or None (got {self.force_limit_adc})")
        if self.max_duration is not None and not self.max_duration > 0:
            raise ValueError(f"max_duration must be > 0 s or None (got {self.max_duration})")


@dataclass
class SessionResult:
    reason: StopReason  #: why the session ended
    info: Optional[p.Info]  #: the device's answer to hello
    telemetry_frames: int = 0  #: telemetry frames handed to the controller
    commands_sent: int = 0
    device_watchdog_stops: int = 0
    stop_confirmed: bool = False  #: the device confirmed the final stop
    detail: str = ""  #: a one-line explanation (the error text, the limit, ...)
    link_stats: dict = field(default_factory=dict)
    error: str = ""  #: an exception inside the loop, as one line ("" if none)

    @property
    def reason_name(self) -> str:
        """``reason.name``, or ``HOST_ERROR`` when an exception ended the loop."""
        return "HOST_ERROR" if self.error and self.reason == StopReason.HOST_REQUEST else self.reason.name


def _stop(link: SerialLink, reason: StopReason, timeout: float, attempts: int = 3) -> bool:
    """Send Stop and wait for the device's Stop confirmation, sending it again (up to
    ``attempts`` times within ``timeout``) in case a noisy link lost it; False if the link is
    gone or the device never confirmed."""
    try:
        for _ in range(attempts):
            link.send(p.Stop(reason))
            deadline = time.monotonic() + timeout / attempts
            while True:
                frame = link.receive(max(0.0, deadline - time.monotonic()))
                if frame is None:
                    break
                if isinstance(frame.message, p.Stop) and frame.message.reason == StopReason.HOST_REQUEST:
                    return True
        return False
    except (LinkError, KeyboardInterrupt):
        return False


def run_session(link: SerialLink, controller: Callable[[p.Frame], Optional[p.Command]],
                options: Optional[SessionOptions] = None,
                on_info: Optional[Callable[[p.Info], None]] = None) -> SessionResult:
    """Hello, then ``controller(frame)`` per telemetry frame with its command sent back, then Stop.

    ``on_info(info)`` sees the device's answer to hello before any command; if it raises (the
    device does not match the configuration), Stop is sent and the exception propagates.
    Raises only for a failed hello (no device, another protocol version, a device error, a
    refused Info): then nothing has moved.
    """
    options = options or SessionOptions()
    info = link.hello(timeout=options.hello_timeout)
    if on_info is not None:
        try:
            on_info(info)
        except BaseException:
            _stop(link, StopReason.DEVICE_FAULT, options.stop_timeout)
            raise
    result = SessionResult(reason=StopReason.FINISHED, info=info)
    timeout = options.telemetry_timeout
    start = time.monotonic()
    limit = options.force_limit_adc
    try:
        while True:
            if options.max_duration is not None and time.monotonic() - start >= options.max_duration:
                result.reason, result.detail = StopReason.FINISHED, f"max_duration {options.max_duration:g} s reached"
                break
            try:
                frame = link.receive(timeout)
            except LinkLost as error:
                result.reason, result.detail = StopReason.LINK_LOST, str(error)
                break
            if frame is None:
                result.reason = StopReason.LINK_LOST
                result.detail = f"no telemetry for {timeout:g} s"
                break
            message = frame.message
            if isinstance(message, p.Stop):
                if message.reason == StopReason.WATCHDOG:
                    result.device_watchdog_stops += 1
                    if options.continue_after_watchdog:
                        continue
                reason = StopReason.FORCE_LIMIT if message.reason == StopReason.FORCE_LIMIT else StopReason.DEVICE_FAULT
                result.reason, result.detail = reason, f"device stopped the motors ({getattr(message.reason, 'name', message.reason)})"
                break
            if isinstance(message, p.Error):
                result.reason = StopReason.DEVICE_FAULT
                result.detail = f"device error {getattr(message.code, 'name', message.code)}: {message.text}"
                break
            if not isinstance(message, p.Telemetry):
                continue
            result.telemetry_frames += 1
            if message.status & TelemetryStatus.FORCE_LIMIT_STOPPED:
                result.reason, result.detail = StopReason.FORCE_LIMIT, "device reports its force hard limit"
                break
            if limit is not None and message.force_adc.size and int(np.max(np.abs(message.force_adc.astype(np.int64)))) > limit:
                result.reason, result.detail = StopReason.FORCE_LIMIT, f"force ADC beyond the host limit {limit}"
                break
            command = controller(frame)
            if command is None:
                result.reason, result.detail = StopReason.FINISHED, "controller finished"
                break
            if command.reference_sequence == 0:
                command.reference_sequence = frame.sequence
            try:
                link.send(command)
            except LinkLost as error:
                result.reason, result.detail = StopReason.LINK_LOST, str(error)
                break
            result.commands_sent += 1
    except KeyboardInterrupt:
        result.reason, result.detail = StopReason.USER_INTERRUPT, "interrupted"
    except MalformedFrame as error:
        result.reason, result.detail = StopReason.DEVICE_FAULT, str(error).splitlines()[0]
        result.error = f"{type(error).__name__}: {result.detail}"
    except Exception as error:  # noqa: BLE001 - every way out sends Stop; the caller keeps the log
        text = str(error).splitlines()[0] if str(error) else ""
        result.reason = StopReason.HOST_REQUEST
        result.error = f"{type(error).__name__}: {text}" if text else type(error).__name__
        result.detail = f"host error: {result.error}"
    stop_reason = StopReason.HOST_REQUEST if result.reason in (StopReason.FINISHED, StopReason.HOST_REQUEST) else result.reason
    try:
        result.stop_confirmed = _stop(link, stop_reason, options.stop_timeout)
    except Exception:  # noqa: BLE001 - a sink failing during the stop: the stop was still sent or the link is gone
        result.stop_confirmed = False
    result.link_stats = link.stats()
    return result
