"""The psdtrace wire protocol (documented byte by byte in ``docs/protocol.md``).

A frame on the wire is ``COBS(header || payload || crc32) || 0x00``:

* header, 8 bytes little-endian: ``u8 version, u8 message_type, u16 payload_length, u32 sequence``;
* payload, ``payload_length`` bytes, little-endian, laid out per message type below;
* ``crc32``: ``zlib.crc32(header || payload)`` as a little-endian u32 (the IEEE/zip CRC-32);
* COBS (consistent overhead byte stuffing, the ``cobs`` package) removes every 0x00, so a
  single 0x00 delimits frames and a receiver resynchronises at the next 0x00 after garbage.

``encode(message, sequence)`` builds the wire bytes of one message; :class:`FrameDecoder` is the
streaming receiver: feed it any bytes, get the valid frames back. It never raises on bad input;
it counts what it rejected (:class:`DecoderStats`).
"""

from __future__ import annotations

import enum
import struct
import zlib
from dataclasses import dataclass, fields
from typing import Any, Callable, ClassVar, Dict, List, NamedTuple, Optional, Tuple, Type, Union

import numpy as np
from cobs import cobs

PROTOCOL_VERSION = 1
DELIMITER = b"\x00"

HEADER = struct.Struct("<BBHI")  # version, message type, payload length, sequence
CRC = struct.Struct("<I")
HEADER_SIZE = HEADER.size  # 8
CRC_SIZE = CRC.size  # 4
MAX_PAYLOAD = 0xFFFF
#: Longest possible COBS-encoded frame (without its delimiter); longer runs are garbage.
MAX_ENCODED_FRAME = HEADER_SIZE + MAX_PAYLOAD + CRC_SIZE + (HEADER_SIZE + MAX_PAYLOAD + CRC_SIZE) // 254 + 1


class MessageType(enum.IntEnum):
    HELLO = 0x01  # host -> device: who are you?
    INFO = 0x02  # device -> host: identity, channel counts, rates
    TELEMETRY = 0x03  # device -> host: one control period of measurements
    COMMAND = 0x04  # host -> device: joint-velocity set-points, LED enable mask
    STOP = 0x05  # either way: motors stopped / stop them now
    HEARTBEAT = 0x06  # either way: I am alive
    ERROR = 0x07  # either way: code + text


class PsdFormat(enum.IntEnum):
    RAW_INT16 = 0  # raw electrode ADC samples, int16 (n, channels)
    AMPLITUDE_FLOAT32 = 1  # already-demodulated electrode amplitudes, float32 (n, channels)


PSD_DTYPES: Dict[PsdFormat, np.dtype] = {PsdFormat.RAW_INT16: np.dtype("<i2"), PsdFormat.AMPLITUDE_FLOAT32: np.dtype("<f4")}


class StopReason(enum.IntEnum):
    HOST_REQUEST = 0
    USER_INTERRUPT = 1
    FORCE_LIMIT = 2
    LINK_LOST = 3
    WATCHDOG = 4
    FINISHED = 5
    DEVICE_FAULT = 6


class ErrorCode(enum.IntEnum):
    BAD_VERSION = 1
    UNKNOWN_TYPE = 2
    BAD_LENGTH = 3
    BAD_CRC = 4
    NOT_READY = 5
    WATCHDOG = 6
    FORCE_LIMIT = 7
    BAD_COMMAND = 8
    INTERNAL = 9


class TelemetryStatus(enum.IntFlag):
    MOTORS_ENABLED = 0x01
    WATCHDOG_STOPPED = 0x02  # the device stopped the motors: no command within its timeout
    FORCE_LIMIT_STOPPED = 0x04  # the device stopped the motors: force ADC beyond its hard limit
    HOST_STOPPED = 0x08  # stopped by a STOP message


def _enum_or_int(enum_type, value: int):
    try:
        return enum_type(value)
    except ValueError:
        return int(value)


class _Message:
    """Equality compares every field, arrays by value and dtype."""

    TYPE: ClassVar[MessageType]

    def __eq__(self, other):
        if type(self) is not type(other):
            return NotImplemented
        for item in fields(self):
            mine, theirs = getattr(self, item.name), getattr(other, item.name)
            if isinstance(mine, np.ndarray) or isinstance(theirs, np.ndarray):
                mine, theirs = np.asarray(mine), np.asarray(theirs)
                if mine.dtype != theirs.dtype or mine.shape != theirs.shape or not np.array_equal(mine, theirs, equal_nan=mine.dtype.kind == "f"):
                    return False
            elif mine != theirs:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]


def _array(name: str, value, dtype, ndim: int) -> np.ndarray:
    array = np.asarray(value)
    if ndim == 1:
        array = np.atleast_1d(array) if array.ndim == 0 else array
    if array.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array (got shape {array.shape})")
    if array.dtype != dtype:
        cast = array.astype(dtype)
        if array.dtype.kind in "iu" and not np.array_equal(cast, array):
            raise ValueError(f"{name} values do not fit {np.dtype(dtype).name}")
        array = cast
    return array


@dataclass(eq=False)
class Hello(_Message):
    """Host -> device: asks for :class:`Info`. ``host`` names the host software (UTF-8, <= 255 bytes)."""

    host: str = ""
    TYPE: ClassVar[MessageType] = MessageType.HELLO


@dataclass(eq=False)
class Info(_Message):
    """Device -> host, the answer to :class:`Hello`."""

    device_id: str  #: device identity, UTF-8, <= 255 bytes
    firmware_version: str  #: UTF-8, <= 255 bytes
    encoder_counts_per_revolution: np.ndarray  #: uint32 per joint [counts/rev], on the motor shaft
    force_channel_count: int  #: force-sensor ADC channels (2 for the paper's sensor)
    psd_channel_count: int = 4  #: PSD electrodes
    led_slot_count: int = 1  #: time-multiplexed LEDs
    psd_format: PsdFormat = PsdFormat.RAW_INT16  #: what the telemetry PSD block holds
    psd_adc_bits: int = 16  #: resolution of the electrode ADC [bits]
    force_adc_bits: int = 24  #: resolution of the force-bridge ADC [bits]
    psd_samples_per_telemetry: int = 0  #: PSD rows per telemetry frame (nominal)
    control_rate: float = 1000.0  #: telemetry / command rate [Hz]
    psd_sample_rate: float = 0.0  #: raw electrode sample rate [Hz]
    psd_samples_per_slot: int = 0  #: raw samples per LED slot (LEDs lit one after the other); 0: one LED, always lit
    led_modulation_frequency: float = 0.0  #: LED modulation [Hz]; 0: unmodulated
    TYPE: ClassVar[MessageType] = MessageType.INFO

    def __post_init__(self):
        self.encoder_counts_per_revolution = _array("encoder_counts_per_revolution", self.encoder_counts_per_revolution, np.uint32, 1)
        self.psd_format = _enum_or_int(PsdFormat, int(self.psd_format))

    @property
    def joint_count(self) -> int:
        return int(self.encoder_counts_per_revolution.shape[0])


@dataclass(eq=False)
class Telemetry(_Message):
    """Device -> host, once per control period.

    ``psd`` holds raw electrode ADC samples (``int16``) or demodulated amplitudes (``float32``,
    one row per LED slot), shape ``(n, channels)``. ``psd_first_sample`` numbers its first row
    in the device's count since the session started (raw: the raw sample index; amplitudes: the
    LED slot index), so the host places rows on the LED schedule and sees lost samples;
    ``led_slot`` is the LED lit for the first row. Decoded arrays are read-only views into the
    frame bytes.
    """

    device_time_us: int  #: device clock at the end of the control period this frame covers [µs]
    encoder_counts: np.ndarray  #: int32 per joint [counts]
    force_adc: np.ndarray  #: int32 per force channel [ADC counts]
    psd: np.ndarray  #: (n, channels) int16 or float32
    led_slot: int = 0  #: LED slot of the first PSD row
    status: int = 0  #: TelemetryStatus bits
    psd_first_sample: int = 0  #: index of the first PSD row (raw sample or LED slot count)
    TYPE: ClassVar[MessageType] = MessageType.TELEMETRY

    def __post_init__(self):
        self.encoder_counts = _array("encoder_counts", self.encoder_counts, np.int32, 1)
        self.force_adc = _array("force_adc", self.force_adc, np.int32, 1)
        psd = np.asarray(self.psd)
        if psd.ndim != 2:
            raise ValueError(f"psd must be a 2-D array (n, channels) (got shape {psd.shape})")
        if psd.dtype not in (np.dtype(np.int16), np.dtype(np.float32)):
            raise ValueError(f"psd must be int16 (raw ADC) or float32 (amplitudes) (got {psd.dtype})")
        self.psd = psd
        self.status = _enum_or_int(TelemetryStatus, int(self.status))

    @property
    def device_time(self) -> float:
        """Device time [s] (divided, not multiplied by 1e-6: a whole number of milliseconds then
        gives exactly the double a simulator computes as ticks / rate)."""
        return self.device_time_us / 1e6

    @property
    def psd_format(self) -> PsdFormat:
        return PsdFormat.RAW_INT16 if self.psd.dtype == np.int16 else PsdFormat.AMPLITUDE_FLOAT32


@dataclass(eq=False)
class Command(_Message):
    """Host -> device: joint-velocity set-points [rad/s] (float64 on the wire, so a run over the
    link applies exactly the rates the in-process loop does) and LED enable bits."""

    joint_velocity: np.ndarray  #: float64 per joint [rad/s]
    led_enable_mask: int = 0  #: bit k lights LED slot k
    reference_sequence: int = 0  #: sequence number of the telemetry this command answers
    TYPE: ClassVar[MessageType] = MessageType.COMMAND

    def __post_init__(self):
        self.joint_velocity = _array("joint_velocity", self.joint_velocity, np.float64, 1)


@dataclass(eq=False)
class Stop(_Message):
    """Host -> device: stop the motors now. Device -> host: the motors were stopped, and why."""

    reason: int = StopReason.HOST_REQUEST
    TYPE: ClassVar[MessageType] = MessageType.STOP

    def __post_init__(self):
        self.reason = _enum_or_int(StopReason, int(self.reason))


@dataclass(eq=False)
class Heartbeat(_Message):
    """Either way: the sender is alive. ``sender_time_us`` is its clock [µs]."""

    sender_time_us: int = 0
    TYPE: ClassVar[MessageType] = MessageType.HEARTBEAT


@dataclass(eq=False)
class Error(_Message):
    """Either way: ``code`` (:class:`ErrorCode` or a device-specific number) and a UTF-8 text."""

    code: int
    text: str = ""
    TYPE: ClassVar[MessageType] = MessageType.ERROR

    def __post_init__(self):
        self.code = _enum_or_int(ErrorCode, int(self.code))


Message = Union[Hello, Info, Telemetry, Command, Stop, Heartbeat, Error]


class Frame(NamedTuple):
    """One valid received frame: its sequence number, the decoded message and its wire bytes
    (COBS-encoded, with the trailing 0x00 delimiter, exactly as they arrived)."""

    sequence: int
    message: Message
    wire: bytes

    @property
    def telemetry(self) -> Telemetry:
        """The message, which must be Telemetry (a ValueError naming the frame otherwise)."""
        if not isinstance(self.message, Telemetry):
            raise ValueError(f"frame {self.sequence}: a {type(self.message).__name__} message where telemetry was expected")
        return self.message


class _LengthError(Exception):
    pass


# ---------------------------------------------------------------------------------------------
# payload layouts

_INFO_FIXED = struct.Struct("<BBBBBBBBHHIddd")  # 40 bytes
_TELEMETRY_FIXED = struct.Struct("<QQBBBBHBB")  # 24 bytes
_COMMAND_FIXED = struct.Struct("<IBBH")  # 8 bytes
_STOP = struct.Struct("<B3x")  # 4 bytes
_HEARTBEAT = struct.Struct("<Q")  # 8 bytes
_ERROR_FIXED = struct.Struct("<HH")  # 4 bytes


def _text_bytes(name: str, text: str, limit: int) -> bytes:
    data = str(text).encode("utf-8")
    if len(data) > limit:
        raise ValueError(f"{name} must be at most {limit} bytes of UTF-8 (got {len(data)})")
    return data


def _count(name: str, value: int, limit: int) -> int:
    value = int(value)
    if not 0 <= value <= limit:
        raise ValueError(f"{name} must be in [0, {limit}] (got {value})")
    return value


def _pack_hello(message: Hello) -> bytes:
    host = _text_bytes("host", message.host, 255)
    return bytes([len(host)]) + host


def _unpack_hello(payload: bytes) -> Hello:
    if len(payload) < 1 or len(payload) != 1 + payload[0]:
        raise _LengthError
    return Hello(host=payload[1:].decode("utf-8", errors="replace"))


def _pack_info(message: Info) -> bytes:
    device_id = _text_bytes("device_id", message.device_id, 255)
    firmware = _text_bytes("firmware_version", message.firmware_version, 255)
    fixed = _INFO_FIXED.pack(
        _count("joint_count", message.joint_count, 255),
        _count("force_channel_count", message.force_channel_count, 255),
        _count("psd_channel_count", message.psd_channel_count, 255),
        _count("led_slot_count", message.led_slot_count, 255),
        _count("psd_format", message.psd_format, 255),
        _count("psd_adc_bits", message.psd_adc_bits, 255),
        _count("force_adc_bits", message.force_adc_bits, 255),
        0,
        _count("psd_samples_per_telemetry", message.psd_samples_per_telemetry, 0xFFFF),
        0,
        _count("psd_samples_per_slot", message.psd_samples_per_slot, 2**32 - 1),
        float(message.control_rate),
        float(message.psd_sample_rate),
        float(message.led_modulation_frequency),
    )
    counts = message.encoder_counts_per_revolution.astype("<u4").tobytes()
    return fixed + counts + bytes([len(device_id)]) + device_id + bytes([len(firmware)]) + firmware


def _unpack_info(payload: bytes) -> Info:
    if len(payload) < _INFO_FIXED.size:
        raise _LengthError
    (joints, forces, psd_channels, slots, psd_format, psd_bits, force_bits, _,
     samples, _, per_slot, control_rate, psd_rate, modulation) = _INFO_FIXED.unpack_from(payload, 0)
    offset = _INFO_FIXED.size
    counts = np.frombuffer(payload, dtype="<u4", count=joints, offset=offset) if joints else np.zeros(0, np.uint32)
    offset += 4 * joints
    texts = []
    for _ in range(2):
        if offset >= len(payload):
            raise _LengthError
        length = payload[offset]
        text = payload[offset + 1: offset + 1 + length]
        if len(text) != length:
            raise _LengthError
        texts.append(text.decode("utf-8", errors="replace"))
        offset += 1 + length
    if offset != len(payload):
        raise _LengthError
    return Info(
        device_id=texts[0], firmware_version=texts[1], encoder_counts_per_revolution=counts.astype(np.uint32),
        force_channel_count=forces, psd_channel_count=psd_channels, led_slot_count=slots,
        psd_format=psd_format, psd_adc_bits=psd_bits, force_adc_bits=force_bits,
        psd_samples_per_telemetry=samples, control_rate=control_rate, psd_sample_rate=psd_rate,
        psd_samples_per_slot=per_slot, led_modulation_frequency=modulation,
    )


def _pack_telemetry(message: Telemetry) -> bytes:
    psd = message.psd
    fixed = _TELEMETRY_FIXED.pack(
        _count("device_time_us", message.device_time_us, 2**64 - 1),
        _count("psd_first_sample", message.psd_first_sample, 2**64 - 1),
        _count("joint_count", message.encoder_counts.shape[0], 255),
        _count("force_channel_count", message.force_adc.shape[0], 255),
        int(message.psd_format),
        _count("led_slot", message.led_slot, 255),
        _count("psd sample count", psd.shape[0], 0xFFFF),
        _count("status", message.status, 255),
        _count("psd channel count", psd.shape[1], 255),
    )
    return b"".join((
        fixed,
        message.encoder_counts.astype("<i4", copy=False).tobytes(),
        message.force_adc.astype("<i4", copy=False).tobytes(),
        np.ascontiguousarray(psd, dtype=PSD_DTYPES[message.psd_format]).tobytes(),
    ))


def _unpack_telemetry(payload: bytes) -> Telemetry:
    if len(payload) < _TELEMETRY_FIXED.size:
        raise _LengthError
    time_us, first, joints, forces, psd_format, slot, samples, status, channels = _TELEMETRY_FIXED.unpack_from(payload, 0)
    try:
        dtype = PSD_DTYPES[PsdFormat(psd_format)]
    except ValueError:
        raise _LengthError from None
    offset = _TELEMETRY_FIXED.size
    if len(payload) != offset + 4 * (joints + forces) + dtype.itemsize * samples * channels:
        raise _LengthError
    encoders = np.frombuffer(payload, dtype="<i4", count=joints, offset=offset)
    offset += 4 * joints
    force = np.frombuffer(payload, dtype="<i4", count=forces, offset=offset)
    offset += 4 * forces
    psd = np.frombuffer(payload, dtype=dtype, count=samples * channels, offset=offset).reshape(samples, channels)
    return Telemetry(device_time_us=time_us, encoder_counts=encoders, force_adc=force, psd=psd, led_slot=slot,
                     status=status, psd_first_sample=first)


def _pack_command(message: Command) -> bytes:
    joints = _count("joint_count", message.joint_velocity.shape[0], 255)
    fixed = _COMMAND_FIXED.pack(
        _count("reference_sequence", message.reference_sequence, 2**32 - 1), joints, 0,
        _count("led_enable_mask", message.led_enable_mask, 0xFFFF),
    )
    return fixed + message.joint_velocity.astype("<f8", copy=False).tobytes()


def _unpack_command(payload: bytes) -> Command:
    if len(payload) < _COMMAND_FIXED.size:
        raise _LengthError
    reference, joints, _, mask = _COMMAND_FIXED.unpack_from(payload, 0)
    if len(payload) != _COMMAND_FIXED.size + 8 * joints:
        raise _LengthError
    velocity = np.frombuffer(payload, dtype="<f8", count=joints, offset=_COMMAND_FIXED.size)
    return Command(joint_velocity=velocity, led_enable_mask=mask, reference_sequence=reference)


def _pack_stop(message: Stop) -> bytes:
    return _STOP.pack(_count("reason", message.reason, 255))


def _unpack_stop(payload: bytes) -> Stop:
    if len(payload) != _STOP.size:
        raise _LengthError
    return Stop(reason=payload[0])


def _pack_heartbeat(message: Heartbeat) -> bytes:
    return _HEARTBEAT.pack(_count("sender_time_us", message.sender_time_us, 2**64 - 1))


def _unpack_heartbeat(payload: bytes) -> Heartbeat:
    if len(payload) != _HEARTBEAT.size:
        raise _LengthError
    return Heartbeat(sender_time_us=_HEARTBEAT.unpack(payload)[0])


def _pack_error(message: Error) -> bytes:
    text = _text_bytes("text", message.text, 0xFFFF - _ERROR_FIXED.size)
    return _ERROR_FIXED.pack(_count("code", message.code, 0xFFFF), len(text)) + text


def _unpack_error(payload: bytes) -> Error:
    if len(payload) < _ERROR_FIXED.size:
        raise _LengthError
    code, length = _ERROR_FIXED.unpack_from(payload, 0)
    if len(payload) != _ERROR_FIXED.size + length:
        raise _LengthError
    return Error(code=code, text=payload[_ERROR_FIXED.size:].decode("utf-8", errors="replace"))


_CODECS: Dict[MessageType, Tuple[Type[_Message], Callable[[Any], bytes], Callable[[bytes], Any]]] = {
    MessageType.HELLO: (Hello, _pack_hello, _unpack_hello),
    MessageType.INFO: (Info, _pack_info, _unpack_info),
    MessageType.TELEMETRY: (Telemetry, _pack_telemetry, _unpack_telemetry),
    MessageType.COMMAND: (Command, _pack_command, _unpack_command),
    MessageType.STOP: (Stop, _pack_stop, _unpack_stop),
    MessageType.HEARTBEAT: (Heartbeat, _pack_heartbeat, _unpack_heartbeat),
    MessageType.ERROR: (Error, _pack_error, _unpack_error),
}
_UNPACK = {int(kind): unpack for kind, (_, _, unpack) in _CODECS.items()}


def encode_payload(message: Message) -> bytes:
    """The little-endian payload of ``message`` (no header, no CRC, no COBS)."""
    kind = getattr(type(message), "TYPE", None)
    if kind not in _CODECS or not isinstance(message, _CODECS[kind][0]):
        raise TypeError(f"not a protocol message: {type(message).__name__}")
    return _CODECS[kind][1](message)  # type: ignore[operator]


def _type_of(message) -> int:
    kind = getattr(type(message), "TYPE", None)
    if kind not in _CODECS:
        raise TypeError(f"not a protocol message: {type(message).__name__}")
    return int(kind)


def frame_bytes(message_type: int, sequence: int, payload: bytes, version: int = PROTOCOL_VERSION) -> bytes:
    """``header || payload || crc32`` before COBS: the bytes the CRC protects, plus the CRC."""
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload must be at most {MAX_PAYLOAD} bytes (got {len(payload)})")
    header = HEADER.pack(version, message_type, len(payload), _count("sequence", sequence, 2**32 - 1))
    body = header + payload
    return body + CRC.pack(zlib.crc32(body))


def encode(message: Message, sequence: int) -> bytes:
    """The wire bytes of ``message``: COBS-encoded frame followed by the 0x00 delimiter."""
    return cobs.encode(frame_bytes(_type_of(message), sequence, encode_payload(message))) + DELIMITER


# ---------------------------------------------------------------------------------------------
# receiving

@dataclass
class DecoderStats:
    """What a :class:`FrameDecoder` saw. Every rejected chunk between two delimiters is counted
    once, under the first check it failed (in this order)."""

    frames: int = 0  #: valid frames delivered
    bytes: int = 0  #: bytes fed
    oversize: int = 0  #: runs longer than MAX_ENCODED_FRAME without a delimiter (discarded)
    cobs_errors: int = 0  #: chunks that are not valid COBS
    length_errors: int = 0  #: too short, payload_length field wrong, or payload not its type's layout
    crc_errors: int = 0  #: CRC-32 mismatch
    bad_versions: int = 0  #: valid CRC but another protocol version
    unknown_types: int = 0  #: valid CRC, our version, unknown message type
    sequence_gaps: int = 0  #: frames missing according to the sequence numbers
    sequence_resets: int = 0  #: a sequence number repeated or went backwards (sender restarted?)
    last_bad_version: Optional[int] = None  #: the last foreign protocol version seen
    last_unknown_type: Optional[int] = None  #: the last unknown message type seen

    @property
    def errors(self) -> int:
        """Rejected chunks of every kind."""
        return self.oversize + self.cobs_errors + self.length_errors + self.crc_errors + self.bad_versions + self.unknown_types

    def as_dict(self) -> dict:
        values = {item.name: getattr(self, item.name) for item in fields(self)}
        values["errors"] = self.errors
        return values


class FrameDecoder:
    """Streaming receiver: ``feed(data)`` returns the valid frames completed by ``data``.

    Garbage, corrupted, truncated or foreign frames are dropped and counted in ``stats``; the
    decoder resynchronises at the next 0x00. Nothing raises. Empty chunks (0x00 0x00) are ignored,
    so a sender may prefix a frame with 0x00 to flush a receiver's partial garbage.
    """

    def __init__(self, max_frame_bytes: int = MAX_ENCODED_FRAME):
        self.max_frame_bytes = int(max_frame_bytes)
        self.stats = DecoderStats()
        self._pending = b""
        self._discarding = False  # inside an oversize run: drop until the next delimiter
        self._last_sequence: Optional[int] = None

    @property
    def pending_bytes(self) -> int:
        """Bytes received after the last delimiter (a frame in progress, or a truncated tail)."""
        return len(self._pending)

    def reset_sequence(self) -> None:
        """Forget the last sequence number (the next frame starts a new count)."""
        self._last_sequence = None

    def feed(self, data) -> List[Frame]:
        data = bytes(data)
        self.stats.bytes += len(data)
        if not data:
            return []
        chunks = data.split(DELIMITER)
        tail = chunks.pop()
        out: List[Frame] = []
        if chunks:
            first = self._pending + chunks[0]
            if self._discarding:
                self._discarding = False
            else:
                self._chunk(first, out)
            for chunk in chunks[1:]:
                self._chunk(chunk, out)
            self._pending = tail
        else:
            self._pending += tail
        if not self._discarding and len(self._pending) > self.max_frame_bytes:
            self.stats.oversize += 1
            self._discarding = True
        if self._discarding:
            self._pending = b""
        return out

    def _chunk(self, encoded: bytes, out: List[Frame]) -> None:
        if not encoded:
            return
        if len(encoded) > self.max_frame_bytes:
            self.stats.oversize += 1
            return
        stats = self.stats
        try:
            raw = cobs.decode(encoded)
        except cobs.DecodeError:
            stats.cobs_errors += 1
            return
        if len(raw) < HEADER_SIZE + CRC_SIZE:
            stats.length_errors += 1
            return
        version, kind, length, sequence = HEADER.unpack_from(raw, 0)
        if length != len(raw) - HEADER_SIZE - CRC_SIZE:
            stats.length_errors += 1
            return
        if zlib.crc32(memoryview(raw)[:-CRC_SIZE]) != CRC.unpack_from(raw, len(raw) - CRC_SIZE)[0]:
            stats.crc_errors += 1
            return
        if version != PROTOCOL_VERSION:
            stats.bad_versions += 1
            stats.last_bad_version = version
            return
        unpack = _UNPACK.get(kind)
        if unpack is None:
            stats.unknown_types += 1
            stats.last_unknown_type = kind
            return
        try:
            message = unpack(raw[HEADER_SIZE:-CRC_SIZE])
        except (_LengthError, ValueError, struct.error):
            stats.length_errors += 1
            return
        self._count_sequence(sequence)
        stats.frames += 1
        out.append(Frame(sequence, message, encoded + DELIMITER))

    def _count_sequence(self, sequence: int) -> None:
        last = self._last_sequence
        self._last_sequence = sequence
        if last is None:
            return
        step = (sequence - last) & 0xFFFFFFFF
        if step == 0 or step > 0x7FFFFFFF:
            self.stats.sequence_resets += 1
        else:
            self.stats.sequence_gaps += step - 1


def decode(data) -> List[Frame]:
    """All valid frames in ``data`` (a convenience over :class:`FrameDecoder`; a trailing
    unterminated frame is ignored)."""
    return FrameDecoder().feed(data)
