"""The crash-safe raw log ``run.psdlog``: every valid frame's wire bytes, appended as it arrives.

File layout (little-endian)::

    offset 0   8 bytes  magic b"\\x89PSDLOG\\n"
           8   u16      log format version (1)
          10   u16      wire protocol version of the frames (protocol.PROTOCOL_VERSION)
          12   u8       direction: 0 = frames received from the device, 1 = frames sent to it
          13   3 bytes  reserved (0)
          16   u64      creation time [ns since the Unix epoch]
          24   ...      the frames, exactly as on the wire: COBS(header|payload|crc32) 0x00 ...

The writer opens the file unbuffered, so each frame is one ``write`` system call: once
:meth:`PsdLogWriter.append` returns, the frame is in the operating system and survives a crash
of the process (``fsync_interval`` also survives a power cut, at a cost). Frames are
self-delimiting and CRC-checked, so the reader is the same :class:`FrameDecoder` as the link: a
truncated last frame (the process died mid-write) or garbage is skipped and counted.
"""

from __future__ import annotations

import os
import struct
import time
from dataclasses import dataclass
from typing import BinaryIO, Iterator, Optional

from psdtrace.hardware import protocol
from psdtrace.hardware.protocol import Frame, FrameDecoder

MAGIC = b"\x89PSDLOG\n"
LOG_FORMAT_VERSION = 1
FILE_HEADER = struct.Struct("<8sHHB3xQ")  # 24 bytes
FROM_DEVICE = 0
TO_DEVICE = 1


@dataclass(frozen=True)
class LogHeader:
    log_format_version: int
    protocol_version: int
    direction: int  #: FROM_DEVICE or TO_DEVICE
    created_unix_ns: int


class PsdLogWriter:
    """Appends wire frames to a new ``.psdlog`` file. ``append`` is the :class:`SerialLink`
    ``frame_sink``. Use as a context manager, or call :meth:`close`."""

    def __init__(self, path, direction: int = FROM_DEVICE, overwrite: bool = False, fsync_interval: Optional[float] = None):
        if direction not in (FROM_DEVICE, TO_DEVICE):
            raise ValueError(f"direction must be {FROM_DEVICE} (from device) or {TO_DEVICE} (to device) (got {direction})")
        if fsync_interval is not None and not fsync_interval > 0:
            raise ValueError(f"fsync_interval must be > 0 s or None (got {fsync_interval})")
        from psdtrace import safe_write

        self.path = os.fspath(path)
        safe_write.check_output(self.path, (), "raw log")  # never a directory, a device or a FIFO
        self._file: BinaryIO = open(self.path, "wb" if overwrite else "xb", buffering=0)
        self._file.write(FILE_HEADER.pack(MAGIC, LOG_FORMAT_VERSION, protocol.PROTOCOL_VERSION, direction, time.time_ns()))
        self.fsync_interval = fsync_interval
        self._last_sync = time.monotonic()
        self.frames = 0
        self.bytes = FILE_HEADER.size

    def append(self, wire: bytes) -> None:
        """Append one frame's wire bytes (ending with the 0x00 delimiter)."""
        self._file.write(wire)
        self.frames += 1
        self.bytes += len(wire)
        if self.fsync_interval is not None and time.monotonic() - self._last_sync >= self.fsync_interval:
            os.fsync(self._file.fileno())
            self._last_sync = time.monotonic()

    def close(self) -> None:
        if not self._file.closed:
            os.fsync(self._file.fileno())
            self._file.close()

    def __enter__(self) -> "PsdLogWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_header(handle: BinaryIO, path: str = "log") -> LogHeader:
    data = handle.read(FILE_HEADER.size)
    if len(data) < FILE_HEADER.size or not data.startswith(MAGIC):
        raise ValueError(f"{path} is not a psdtrace log (no {MAGIC!r} header)")
    magic, log_version, protocol_version, direction, created = FILE_HEADER.unpack(data)
    if log_version != LOG_FORMAT_VERSION:
        raise ValueError(f"{path}: psdlog format version {log_version} is not supported (this psdtrace reads version {LOG_FORMAT_VERSION})")
    if protocol_version != protocol.PROTOCOL_VERSION:
        raise ValueError(f"{path}: frames use protocol version {protocol_version}; this psdtrace speaks version {protocol.PROTOCOL_VERSION}")
    return LogHeader(log_version, protocol_version, direction, created)


class PsdLogReader:
    """Iterates the valid frames of a ``.psdlog`` in file order.

    After iteration, ``stats`` holds the decoder counters (garbage, CRC errors, sequence gaps) and
    ``truncated_tail_bytes`` the bytes of an unterminated last frame, which is ignored.
    """

    def __init__(self, path, chunk_size: int = 1 << 20):
        self.path = os.fspath(path)
        self.chunk_size = int(chunk_size)
        with open(self.path, "rb") as handle:
            self.header = read_header(handle, self.path)
        self.decoder = FrameDecoder()
        self.truncated_tail_bytes = 0

    @property
    def stats(self) -> protocol.DecoderStats:
        return self.decoder.stats

    def __iter__(self) -> Iterator[Frame]:
        self.decoder = FrameDecoder()
        with open(self.path, "rb") as handle:
            handle.seek(FILE_HEADER.size)
            while True:
                data = handle.read(self.chunk_size)
                if not data:
                    break
                yield from self.decoder.feed(data)
        self.truncated_tail_bytes = self.decoder.pending_bytes

    def messages(self) -> Iterator[protocol.Message]:
        for frame in self:
            yield frame.message


def read_psdlog(path) -> Iterator[Frame]:
    """The valid frames of a ``.psdlog`` (see :class:`PsdLogReader` for the counters)."""
    return iter(PsdLogReader(path))


def convert(path, writer, info: Optional[protocol.Info] = None) -> dict:
    """Replay a ``.psdlog`` into a recording writer (``psdtrace convert run.psdlog --output run.h5``).

    ``writer`` is duck-typed, so the HDF5 recording module plugs in without this module
    importing it: ``writer.begin(info, header)`` once with the device's :class:`Info` (the first
    Info frame of the log), then ``writer.append(frame)`` for every later valid frame in order
    (telemetry, stops, errors, heartbeats), then ``writer.finish(summary)``. Returns the summary:
    frames read, sequence gaps, rejected chunks, truncated tail bytes.

    ``info``: the device's Info as saved beside the log (its sidecar), used when the log's own
    Info frame is damaged (a telemetry frame comes before any Info). Without it, a log without
    an Info frame is a ValueError (telemetry cannot be interpreted without the channel counts).
    """
    reader = PsdLogReader(path)
    frames = iter(reader)
    skipped = 0
    pending = None
    for frame in frames:
        if isinstance(frame.message, protocol.Info):
            writer.begin(frame.message, reader.header)
            break
        if info is not None and isinstance(frame.message, protocol.Telemetry):
            writer.begin(info, reader.header)  # the Info frame was lost: the sidecar's copy
            pending = frame
            break
        skipped += 1
    else:
        raise ValueError(f"{reader.path} has no Info frame (the device's answer to hello): cannot convert")
    count = 1
    if pending is not None:
        writer.append(pending)
    for frame in frames:
        writer.append(frame)
        count += 1
    stats = reader.stats
    summary = {
        "frames": count, "frames_before_info": skipped, "sequence_gaps": stats.sequence_gaps,
        "rejected": stats.errors, "truncated_tail_bytes": reader.truncated_tail_bytes,
    }
    if pending is not None:
        summary["info_from_sidecar"] = True
    writer.finish(summary)
    return summary
