"""psdtrace against a real device: the wire protocol (``protocol``, see ``docs/protocol.md``),
the serial link (``link``), the crash-safe raw log (``psdlog``), the device emulator in front
of a plant (``emulator``), the host's experiment loop (``session``), and ``psdtrace run`` /
``psdtrace convert`` on the C++ Controller (``experiment``, imported on use)."""

from psdtrace.hardware.emulator import DeviceEmulator, EmulatorOptions, Plant, serve_port, serve_pty
from psdtrace.hardware.link import (
    DeviceError,
    LinkError,
    LinkLost,
    LinkTimeout,
    PortNotFoundError,
    ProtocolMismatchError,
    SerialLink,
)
from psdtrace.hardware.protocol import (
    PROTOCOL_VERSION,
    Command,
    Error,
    Frame,
    FrameDecoder,
    Heartbeat,
    Hello,
    Info,
    Stop,
    Telemetry,
    decode,
    encode,
)
from psdtrace.hardware.psdlog import PsdLogReader, PsdLogWriter, read_psdlog
from psdtrace.hardware.session import SessionOptions, SessionResult, run_session

__all__ = [
    "PROTOCOL_VERSION", "Command", "DeviceEmulator", "DeviceError", "EmulatorOptions", "Plant", "serve_port", "serve_pty", "Error", "Frame", "FrameDecoder", "Heartbeat",
    "Hello", "Info", "LinkError", "LinkLost", "LinkTimeout", "PortNotFoundError",
    "ProtocolMismatchError", "PsdLogReader", "PsdLogWriter", "SerialLink", "Stop", "Telemetry",
    "decode", "encode", "read_psdlog", "SessionOptions", "SessionResult", "run_session",
]
