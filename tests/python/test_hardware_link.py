"""SerialLink over a real pty (pyserial on the slave, a device thread on the master)."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from cobs import cobs

from hardware_helpers import DeviceSide, Pty, inject_faults, sample_messages, telemetry, wait_until
from psdtrace.hardware import protocol as p
from psdtrace.hardware.link import (
    DeviceError,
    LinkError,
    LinkLost,
    LinkTimeout,
    PortNotFoundError,
    ProtocolMismatchError,
    SerialLink,
)


@pytest.fixture
def pty():
    with Pty() as pair:
        yield pair


def info_message() -> p.Info:
    return p.Info(device_id="pty-device", firmware_version="0.1", encoder_counts_per_revolution=[2000, 2000, 2000],
                  force_channel_count=2, psd_samples_per_telemetry=10, control_rate=1000.0, psd_sample_rate=10000.0)


def test_every_message_type_round_trips_both_ways_over_a_pty(pty):
    messages = sample_messages(np.random.default_rng(10))
    with DeviceSide(pty.device_fd) as device, SerialLink(pty.path) as link:
        for message in messages:
            link.send(message)
            device.send(message)
        received = [link.receive(timeout=5.0) for _ in messages]
        assert wait_until(lambda: len(device.received) == len(messages))
    assert [frame.message for frame in received] == messages
    assert [frame.sequence for frame in received] == list(range(len(messages)))
    assert [frame.message for frame in device.received] == messages
    assert [frame.sequence for frame in device.received] == list(range(len(messages)))
    stats = link.stats()
    assert stats["frames"] == len(messages) and stats["errors"] == 0 and stats["frames_sent"] == len(messages)
    assert stats["bytes"] == sum(len(p.encode(m, i)) for i, m in enumerate(messages)) == stats["bytes_sent"]


def test_hello_returns_the_device_info(pty):
    info = info_message()
    handler = lambda frame: [info] if isinstance(frame.message, p.Hello) else []  # noqa: E731
    with DeviceSide(pty.device_fd, handler) as device, SerialLink(pty.path) as link:
        assert link.hello(timeout=5.0) == info
    assert device.received[0].message == p.Hello(host="psdtrace")


def test_a_device_speaking_another_protocol_version_gives_one_clear_message(pty):
    def handler(frame):
        raw = p.frame_bytes(int(p.MessageType.INFO), 0, p.encode_payload(info_message()), version=2)
        device.write(cobs.encode(raw) + b"\x00")

    device = DeviceSide(pty.device_fd, handler)
    with device, SerialLink(pty.path) as link:
        with pytest.raises(ProtocolMismatchError) as caught:
            link.hello(timeout=0.5)
    assert str(caught.value) == f"device on {pty.path} speaks protocol version 2; psdtrace speaks version 1"
    assert isinstance(caught.value, ValueError)


def test_an_unknown_message_type_gives_one_clear_message(pty):
    def handler(frame):
        device.write(cobs.encode(p.frame_bytes(0x42, 0, b"\x01\x02")) + b"\x00")

    device = DeviceSide(pty.device_fd, handler)
    with device, SerialLink(pty.path) as link:
        with pytest.raises(ProtocolMismatchError, match="sent message type 0x42, unknown to protocol version 1"):
            link.hello(timeout=0.5)
        assert link.stats()["unknown_types"] == 1


def test_a_silent_device_times_out_and_a_device_error_is_raised(pty):
    with DeviceSide(pty.device_fd) as device, SerialLink(pty.path) as link:
        with pytest.raises(LinkTimeout, match=f"no Info from {pty.path} within 0.2 s"):
            link.hello(timeout=0.2)
        assert link.receive(timeout=0.05) is None
        device.handler = lambda frame: [p.Error(p.ErrorCode.NOT_READY, "motors not homed")]
        with pytest.raises(DeviceError, match="device error NOT_READY: motors not homed"):
            link.hello(timeout=5.0)


def test_a_port_that_does_not_exist_is_one_clear_message():
    with pytest.raises(PortNotFoundError) as caught:
        SerialLink("/dev/psdtrace-no-such-port")
    assert str(caught.value) == "serial port /dev/psdtrace-no-such-port does not exist"
    assert isinstance(caught.value, FileNotFoundError)


def test_bad_link_options_name_the_field(pty):
    with pytest.raises(ValueError, match="overflow must be one of"):
        SerialLink(pty.path, overflow="newest")
    with pytest.raises(ValueError, match="queue_size must be >= 1"):
        SerialLink(pty.path, queue_size=0)


@pytest.mark.parametrize("rate", [3e-4, 1e-3])
def test_faults_over_the_pty_are_detected_counted_and_the_link_keeps_going(pty, rate):
    rng = np.random.default_rng(int(rate * 1e5))
    messages = [telemetry(rng, rows=20) for _ in range(1500)]
    wires = [p.encode(message, i) for i, message in enumerate(messages)]
    stream, touched = inject_faults(wires, rate, rng)
    stream += p.encode(messages[0], len(wires))  # a clean last frame closes the last gap
    logged = []
    with SerialLink(pty.path, queue_size=len(wires) + 1, frame_sink=logged.append) as link:
        device = DeviceSide(pty.device_fd)
        with device:
            for start in range(0, len(stream), 4096):
                device.write(stream[start:start + 4096])
            frames = []
            while True:
                frame = link.receive(timeout=5.0)
                assert frame is not None, "the link stopped delivering"
                frames.append(frame)
                if frame.sequence == len(wires):
                    break
        stats = link.stats()
    delivered = [frame.sequence for frame in frames[:-1]]
    assert set(delivered) == set(range(len(wires))) - touched and delivered == sorted(delivered)
    for frame in frames[:-1]:
        assert frame.message == messages[frame.sequence]
    # gaps are counted from the first frame received on
    assert stats["sequence_gaps"] == len({i for i in touched if i > delivered[0]}) > 0
    assert stats["errors"] >= sum(1 for i in touched if i - 1 not in touched)
    assert stats["cobs_errors"] + stats["crc_errors"] + stats["length_errors"] == stats["errors"]
    assert stats["bytes"] == len(stream) and stats["queue_drops"] == 0
    assert logged == [frame.wire for frame in frames]  # the sink saw every valid frame, in order


def test_drop_oldest_keeps_the_newest_frames_and_counts_drops(pty):
    rng = np.random.default_rng(11)
    with DeviceSide(pty.device_fd) as device, SerialLink(pty.path, queue_size=10) as link:
        for _ in range(100):
            device.send(telemetry(rng))
        assert wait_until(lambda: link.stats()["frames"] == 100)
        assert link.stats()["queue_drops"] == 90
        assert [link.receive(0.1).sequence for _ in range(10)] == list(range(90, 100))
        assert link.receive(timeout=0.01) is None


def test_block_policy_loses_nothing_with_a_slow_consumer(pty):
    rng = np.random.default_rng(12)
    with DeviceSide(pty.device_fd) as device, SerialLink(pty.path, queue_size=4, overflow="block") as link:
        writer = threading.Thread(target=lambda: [device.send(telemetry(rng)) for _ in range(200)])
        writer.start()
        sequences = []
        for _ in range(200):
            frame = link.receive(timeout=5.0)
            sequences.append(frame.sequence)
            if len(sequences) % 50 == 0:
                time.sleep(0.05)  # let the queue fill
        writer.join()
        assert sequences == list(range(200)) and link.stats()["queue_drops"] == 0


def test_receive_latest_skips_to_the_newest_frame(pty):
    rng = np.random.default_rng(13)
    with DeviceSide(pty.device_fd) as device, SerialLink(pty.path) as link:
        for _ in range(20):
            device.send(telemetry(rng))
        assert wait_until(lambda: link.stats()["frames"] == 20)
        assert link.receive_latest(timeout=1.0).sequence == 19
        assert link.stats()["queued"] == 0


def test_losing_the_device_end_raises_link_lost_and_close_is_clean():
    pair = Pty()
    link = SerialLink(pair.path)
    try:
        with DeviceSide(pair.device_fd) as device:
            device.send(p.Heartbeat(1))
        assert link.receive(timeout=5.0).message == p.Heartbeat(1)
        pair.close()  # the device end goes away (a pty master closing: the slave reads EIO)
        with pytest.raises(LinkLost, match=f"serial link {pair.path} lost"):
            link.receive(timeout=5.0)
        with pytest.raises(LinkLost):
            link.send(p.Heartbeat(2))
    finally:
        link.close()
    link.close()  # idempotent
    assert not link._reader.is_alive()
    with pytest.raises(LinkError, match="lost|closed"):
        link.send(p.Heartbeat(3))
