"""The crash-safe raw log: every frame written as it arrives, read back tolerating a truncated
tail and garbage."""

from __future__ import annotations

import os
import struct
import subprocess
import sys

import numpy as np
import pytest

from hardware_helpers import DeviceSide, Pty, sample_messages, telemetry, wait_until
from psdtrace.hardware import protocol as p
from psdtrace.hardware.link import SerialLink
from psdtrace.hardware.psdlog import FILE_HEADER, FROM_DEVICE, MAGIC, TO_DEVICE, PsdLogReader, PsdLogWriter, read_psdlog


def write_log(path, messages):
    with PsdLogWriter(path) as log:
        for i, message in enumerate(messages):
            log.append(p.encode(message, i))


def test_round_trip_of_every_message_type_and_the_header(tmp_path):
    messages = sample_messages(np.random.default_rng(20))
    path = tmp_path / "run.psdlog"
    write_log(path, messages)
    data = path.read_bytes()
    assert data[:8] == MAGIC
    magic, log_version, protocol_version, direction, created = struct.unpack("<8sHHB3xQ", data[:24])
    assert (log_version, protocol_version, direction) == (1, 1, FROM_DEVICE) and created > 0
    assert data[24:] == b"".join(p.encode(m, i) for i, m in enumerate(messages))  # the wire bytes themselves
    reader = PsdLogReader(path)
    assert list(reader.messages()) == messages
    assert reader.stats.errors == 0 and reader.truncated_tail_bytes == 0 and reader.header.direction == FROM_DEVICE


def test_every_truncation_point_of_the_last_frame_loses_only_that_frame(tmp_path):
    rng = np.random.default_rng(21)
    messages = [telemetry(rng) for _ in range(5)]
    path = tmp_path / "full.psdlog"
    write_log(path, messages)
    data = path.read_bytes()
    last = len(p.encode(messages[-1], 4))
    for cut in range(1, last + 1):
        truncated = tmp_path / "cut.psdlog"
        truncated.write_bytes(data[:-cut])
        reader = PsdLogReader(truncated)
        assert list(reader.messages()) == messages[:4], cut
        assert reader.truncated_tail_bytes == last - cut
        assert reader.stats.errors == 0


def test_garbage_inside_the_log_is_skipped_and_counted(tmp_path):
    rng = np.random.default_rng(22)
    messages = [telemetry(rng) for _ in range(6)]
    wires = [p.encode(m, i) for i, m in enumerate(messages)]
    path = tmp_path / "garbage.psdlog"
    with PsdLogWriter(path) as log:
        for i, wire in enumerate(wires):
            log.append(wire if i != 2 else wire[:10] + b"\x55\x66" + wire[12:])  # frame 2 corrupted
            if i == 3:
                log.append(b"\x13\x37\x00")  # garbage between frames
    reader = PsdLogReader(path, chunk_size=7)  # tiny chunks: frames span reads
    frames = list(reader)
    assert [f.sequence for f in frames] == [0, 1, 3, 4, 5]
    assert [f.message for f in frames] == [messages[i] for i in (0, 1, 3, 4, 5)]
    assert reader.stats.errors == 2 and reader.stats.sequence_gaps == 1


def test_a_killed_writer_leaves_a_readable_log(tmp_path):
    """A process appending frames is killed mid-run; every frame written before is readable."""
    path = tmp_path / "killed.psdlog"
    script = (
        "import sys, numpy as np\n"
        "from psdtrace.hardware import protocol as p\n"
        "from psdtrace.hardware.psdlog import PsdLogWriter\n"
        "log = PsdLogWriter(sys.argv[1])\n"
        "for i in range(10**9):\n"
        "    log.append(p.encode(p.Heartbeat(i), i))\n"
        "    if i == 500: print('ready', flush=True)\n"
    )
    process = subprocess.Popen([sys.executable, "-c", script, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().strip() == "ready"
    finally:
        process.kill()
        process.wait()
        process.stdout.close()
    reader = PsdLogReader(path)
    frames = list(reader)
    assert len(frames) > 500
    assert [f.message.sender_time_us for f in frames] == list(range(len(frames)))
    assert reader.stats.errors == 0 and reader.stats.sequence_gaps == 0


def test_the_link_sink_logs_every_valid_frame_as_it_arrives(tmp_path):
    rng = np.random.default_rng(23)
    messages = [telemetry(rng) for _ in range(50)]
    path = tmp_path / "run.psdlog"
    sent_path = tmp_path / "run.sent.psdlog"
    with Pty() as pair, PsdLogWriter(path) as log, PsdLogWriter(sent_path, direction=TO_DEVICE) as sent:
        with DeviceSide(pair.device_fd) as device, SerialLink(pair.path, frame_sink=log.append, sent_sink=sent.append) as link:
            commands = [p.Command([0.1 * i, 0.0, 0.0], reference_sequence=i) for i in range(5)]
            for command in commands:
                link.send(command)
            assert [f.message for f in read_psdlog(sent_path)] == commands  # on disk once sent
            for i, message in enumerate(messages):
                device.send(message)
                if i == 20:
                    device.write(b"\x01\x02\x03garbage\x00")
            assert wait_until(lambda: link.stats()["frames"] == len(messages))
            assert wait_until(lambda: log.frames == len(messages))
            # already on disk while the link is still open
            assert [f.message for f in read_psdlog(path)] == messages
    assert [f.message for f in read_psdlog(path)] == messages


def test_bad_files_and_options_give_clear_errors(tmp_path):
    not_a_log = tmp_path / "x.psdlog"
    not_a_log.write_bytes(b"hello world, this is not a log at all")
    with pytest.raises(ValueError, match="is not a psdtrace log"):
        PsdLogReader(not_a_log)
    future = tmp_path / "future.psdlog"
    future.write_bytes(FILE_HEADER.pack(MAGIC, 9, 1, 0, 0))
    with pytest.raises(ValueError, match="psdlog format version 9 is not supported"):
        PsdLogReader(future)
    other_protocol = tmp_path / "v2.psdlog"
    other_protocol.write_bytes(FILE_HEADER.pack(MAGIC, 1, 2, 0, 0))
    with pytest.raises(ValueError, match="frames use protocol version 2"):
        PsdLogReader(other_protocol)
    existing = tmp_path / "exists.psdlog"
    existing.write_bytes(b"")
    with pytest.raises(FileExistsError):
        PsdLogWriter(existing)
    with PsdLogWriter(existing, overwrite=True, direction=TO_DEVICE) as log:
        log.append(p.encode(p.Stop(), 0))
    assert PsdLogReader(existing).header.direction == TO_DEVICE
    with pytest.raises(ValueError, match="direction must be"):
        PsdLogWriter(tmp_path / "d.psdlog", direction=5)
    assert not os.path.exists(tmp_path / "d.psdlog")


class ListWriter:
    """A recording writer that keeps what it was given (the HDF5 writer has the same calls)."""

    def __init__(self):
        self.info, self.frames, self.summary = None, [], None

    def begin(self, info, header):
        self.info, self.header = info, header

    def append(self, frame):
        self.frames.append(frame)

    def finish(self, summary):
        self.summary = summary


def test_convert_replays_info_then_every_frame_and_tolerates_a_truncated_tail(tmp_path):
    messages = sample_messages(np.random.default_rng(24))
    info = messages[1]
    stream = [p.Heartbeat(7), info] + [telemetry(np.random.default_rng(i)) for i in range(10)] + [p.Stop()]
    path = tmp_path / "run.psdlog"
    write_log(path, stream)
    data = path.read_bytes()
    path.write_bytes(data[:-5])  # the process died while writing the stop frame
    writer = ListWriter()
    from psdtrace.hardware.psdlog import convert

    summary = convert(path, writer)
    assert writer.info == info and writer.header.direction == FROM_DEVICE
    assert [f.message for f in writer.frames] == stream[2:-1]
    assert writer.summary == summary == {"frames": 11, "frames_before_info": 1, "sequence_gaps": 0, "rejected": 0,
                                         "truncated_tail_bytes": len(p.encode(p.Stop(), 12)) - 5}


def test_convert_without_info_is_a_clear_error(tmp_path):
    path = tmp_path / "noinfo.psdlog"
    write_log(path, [telemetry(np.random.default_rng(1))])
    from psdtrace.hardware.psdlog import convert

    with pytest.raises(ValueError, match="has no Info frame"):
        convert(path, ListWriter())
