"""The wire protocol: golden byte vectors, an independent reference encoder, round trips,
the streaming decoder under faults, hypothesis fuzzing, bad input."""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hardware_helpers import inject_faults, sample_messages, telemetry
from psdtrace.hardware import protocol as p

GOLDEN = Path(__file__).resolve().parents[1] / "data" / "protocol_golden.json"


# ---------------------------------------------------------------------------------------------
# independent reference: COBS and the frame layout written from the spec, byte by byte

def reference_cobs_encode(data: bytes) -> bytes:
    """COBS as in Cheshire & Baker (1999) and the ``cobs`` package: a run of 254 non-zero bytes
    is a 0xFF block; when the data ends right after such a block no final 0x01 block follows."""
    out, block = bytearray(), bytearray()
    full_block_last = False
    for byte in data:
        full_block_last = False
        if byte == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(byte)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
                full_block_last = True
    if not full_block_last:
        out += bytes([len(block) + 1]) + block
    return bytes(out)


def reference_frame(version: int, kind: int, sequence: int, payload: bytes) -> bytes:
    body = bytes([version, kind]) + len(payload).to_bytes(2, "little") + sequence.to_bytes(4, "little") + payload
    return reference_cobs_encode(body + zlib.crc32(body).to_bytes(4, "little")) + b"\x00"


def test_reference_cobs_agrees_with_the_cobs_package():
    rng = np.random.default_rng(3)
    from cobs import cobs

    for length in list(range(0, 600, 7)) + [253, 254, 255, 508, 509]:
        for zeros in (0.0, 0.01, 0.5):
            data = rng.integers(1, 256, length, dtype=np.uint8)
            data[rng.random(length) < zeros] = 0
            data = data.tobytes()
            assert cobs.encode(data) == reference_cobs_encode(data), (length, zeros)


def test_telemetry_layout_matches_the_spec_written_independently():
    message = p.Telemetry(
        device_time_us=0x0102030405060708, encoder_counts=[1, -2, 3], force_adc=[-8388608, 8388607],
        psd=np.array([[1, -1, 32767, -32768], [0, 256, 512, 1024]], np.int16), led_slot=1, status=5,
        psd_first_sample=2**40 + 7,
    )
    payload = struct.pack("<QQBBBBHBB", 0x0102030405060708, 2**40 + 7, 3, 2, 0, 1, 2, 5, 4)
    payload += struct.pack("<3i", 1, -2, 3) + struct.pack("<2i", -8388608, 8388607)
    payload += struct.pack("<8h", 1, -1, 32767, -32768, 0, 256, 512, 1024)
    assert p.encode(message, 0xDEADBEEF) == reference_frame(1, 0x03, 0xDEADBEEF, payload)


def test_command_info_and_small_layouts_match_the_spec():
    command = p.Command(joint_velocity=[0.5, -0.25, 2.0], led_enable_mask=0x0102, reference_sequence=77)
    payload = struct.pack("<IBBH3d", 77, 3, 0, 0x0102, 0.5, -0.25, 2.0)
    assert p.encode(command, 5) == reference_frame(1, 0x04, 5, payload)
    assert p.encode(p.Stop(p.StopReason.WATCHDOG), 1) == reference_frame(1, 0x05, 1, bytes([4, 0, 0, 0]))
    assert p.encode(p.Heartbeat(42), 2) == reference_frame(1, 0x06, 2, struct.pack("<Q", 42))
    assert p.encode(p.Error(p.ErrorCode.NOT_READY, "wait"), 3) == reference_frame(1, 0x07, 3, struct.pack("<HH", 5, 4) + b"wait")
    assert p.encode(p.Hello("ab"), 4) == reference_frame(1, 0x01, 4, b"\x02ab")
    info = p.Info(device_id="dev", firmware_version="fw", encoder_counts_per_revolution=[2000, 4096],
                  force_channel_count=2, psd_channel_count=4, led_slot_count=3, psd_format=p.PsdFormat.AMPLITUDE_FLOAT32,
                  psd_adc_bits=12, force_adc_bits=24, psd_samples_per_telemetry=100, control_rate=1000.0, psd_sample_rate=1e5,
                  psd_samples_per_slot=250, led_modulation_frequency=1e4)
    payload = struct.pack("<8BHHIddd", 2, 2, 4, 3, 1, 12, 24, 0, 100, 0, 250, 1000.0, 1e5, 1e4) + struct.pack("<2I", 2000, 4096)
    payload += b"\x03dev\x02fw"
    assert p.encode(info, 0) == reference_frame(1, 0x02, 0, payload)


# ---------------------------------------------------------------------------------------------
# golden vectors (tests/data/protocol_golden.json): for firmware authors to check against

def message_from_json(entry: dict):
    kind, values = entry["type"], dict(entry["fields"])
    if kind == "telemetry":
        values["psd"] = np.array(values["psd"], dtype={"int16": np.int16, "float32": np.float32}[values.pop("psd_dtype")])
    return {
        "hello": p.Hello, "info": p.Info, "telemetry": p.Telemetry, "command": p.Command,
        "stop": p.Stop, "heartbeat": p.Heartbeat, "error": p.Error,
    }[kind](**values)


def test_golden_vectors_encode_and_decode():
    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))
    assert golden["protocol_version"] == p.PROTOCOL_VERSION
    kinds = set()
    for entry in golden["valid"]:
        message = message_from_json(entry)
        wire = bytes.fromhex(entry["wire_hex"])
        assert p.encode(message, entry["sequence"]) == wire, entry["name"]
        frames = p.decode(wire)
        assert len(frames) == 1 and frames[0].sequence == entry["sequence"] and frames[0].message == message, entry["name"]
        kinds.add(entry["type"])
    assert kinds == {"hello", "info", "telemetry", "command", "stop", "heartbeat", "error"}
    for entry in golden["invalid"]:
        decoder = p.FrameDecoder()
        assert decoder.feed(bytes.fromhex(entry["wire_hex"])) == [], entry["name"]
        assert getattr(decoder.stats, entry["counter"]) == 1 and decoder.stats.errors == 1, entry["name"]


# ---------------------------------------------------------------------------------------------
# round trips and the streaming decoder

def test_every_message_type_round_trips_in_one_stream():
    rng = np.random.default_rng(1)
    messages = sample_messages(rng)
    stream = b"".join(p.encode(message, 100 + i) for i, message in enumerate(messages))
    frames = p.FrameDecoder().feed(stream)
    assert [frame.sequence for frame in frames] == list(range(100, 100 + len(messages)))
    for frame, message in zip(frames, messages):
        assert frame.message == message
        assert frame.wire == p.encode(message, frame.sequence)
    assert frames[3].message.psd.dtype == np.float32 and frames[2].message.psd.shape == (10, 4)


def test_frames_split_at_every_byte_boundary_decode_the_same():
    rng = np.random.default_rng(2)
    messages = sample_messages(rng)
    stream = b"".join(p.encode(message, i) for i, message in enumerate(messages))
    for cut in range(0, len(stream), 3):
        decoder = p.FrameDecoder()
        frames = decoder.feed(stream[:cut]) + decoder.feed(stream[cut:])
        assert [f.message for f in frames] == messages
        assert decoder.stats.errors == 0 and decoder.stats.sequence_gaps == 0
    decoder = p.FrameDecoder()
    frames = [frame for byte in stream for frame in decoder.feed(bytes([byte]))]
    assert len(frames) == len(messages) and decoder.stats.bytes == len(stream)


def test_sequence_gaps_and_resets_are_counted_with_wraparound():
    rng = np.random.default_rng(4)
    sequences = [0xFFFFFFFE, 0xFFFFFFFF, 0, 3, 4, 10, 10, 2]
    decoder = p.FrameDecoder()
    for sequence in sequences:
        decoder.feed(p.encode(telemetry(rng), sequence))
    assert decoder.stats.frames == len(sequences)
    assert decoder.stats.sequence_gaps == 2 + 5  # 1..2 missing, 5..9 missing
    assert decoder.stats.sequence_resets == 2  # 10 repeated, then back to 2


@pytest.mark.parametrize("rate", [1e-4, 1e-3])
def test_faults_every_corrupted_frame_is_rejected_and_counted(rate):
    rng = np.random.default_rng(int(rate * 1e6))
    messages = [telemetry(rng, rows=int(rng.integers(0, 40))) for _ in range(3000)]
    wires = [p.encode(message, i) for i, message in enumerate(messages)]
    stream, touched = inject_faults(wires, rate, rng)
    stream += b"".join(p.encode(messages[0], len(wires) + i) for i in range(2))  # clean tail closes the last gap
    assert touched, "the fault injector must have touched frames"
    decoder = p.FrameDecoder()
    frames = []
    for start in range(0, len(stream), 997):  # arbitrary chunking
        frames += decoder.feed(stream[start:start + 997])
    delivered = {frame.sequence for frame in frames if frame.sequence < len(wires)}
    for frame in frames[:-2]:
        assert frame.message == messages[frame.sequence]  # no corrupted frame accepted
    assert delivered == set(range(len(wires))) - touched  # exactly the touched frames are lost
    # gaps are counted from the first frame received on
    assert decoder.stats.sequence_gaps == len({i for i in touched if i > min(delivered)})
    runs = sum(1 for i in touched if i - 1 not in touched)
    assert decoder.stats.errors >= runs  # every corruption is counted
    assert decoder.stats.cobs_errors + decoder.stats.crc_errors + decoder.stats.length_errors == decoder.stats.errors


def test_garbage_without_delimiter_is_discarded_as_oversize_then_resynchronised():
    decoder = p.FrameDecoder(max_frame_bytes=1000)
    rng = np.random.default_rng(5)
    assert decoder.feed(bytes(rng.integers(1, 256, 5000, dtype=np.uint8))) == []
    assert decoder.pending_bytes == 0 and decoder.stats.oversize == 1
    message = telemetry(rng)
    frames = decoder.feed(b"\x07\x07" + b"\x00" + p.encode(message, 1))
    assert [f.message for f in frames] == [message]
    assert decoder.stats.oversize == 1 and decoder.stats.errors == 1


def test_another_protocol_version_and_an_unknown_type_are_counted_and_remembered():
    decoder = p.FrameDecoder()
    payload = p.encode_payload(p.Heartbeat(1))
    from cobs import cobs

    assert decoder.feed(cobs.encode(p.frame_bytes(int(p.MessageType.HEARTBEAT), 0, payload, version=2)) + b"\x00") == []
    assert decoder.feed(cobs.encode(p.frame_bytes(0x42, 1, b"abc")) + b"\x00") == []
    assert decoder.stats.bad_versions == 1 and decoder.stats.last_bad_version == 2
    assert decoder.stats.unknown_types == 1 and decoder.stats.last_unknown_type == 0x42
    assert decoder.stats.frames == 0


def test_valid_crc_with_an_inconsistent_payload_is_a_length_error():
    from cobs import cobs

    decoder = p.FrameDecoder()
    good = p.encode_payload(telemetry(np.random.default_rng(6)))
    for payload in (good[:-1], good + b"\x01", b"", good[:10]):
        decoder.feed(cobs.encode(p.frame_bytes(int(p.MessageType.TELEMETRY), 0, payload)) + b"\x00")
    assert decoder.stats.length_errors == 4 and decoder.stats.frames == 0


@settings(max_examples=300, deadline=None)
@given(st.lists(st.binary(max_size=300), max_size=12))
def test_fuzz_arbitrary_bytes_never_raise(chunks):
    decoder = p.FrameDecoder(max_frame_bytes=200)
    for chunk in chunks:
        for frame in decoder.feed(chunk):
            assert isinstance(frame, p.Frame)
    assert decoder.stats.bytes == sum(map(len, chunks))


@settings(max_examples=300, deadline=None)
@given(kind=st.integers(0, 255), version=st.sampled_from([1, 1, 1, 0, 2, 255]), payload=st.binary(max_size=200),
       sequence=st.integers(0, 2**32 - 1))
def test_fuzz_valid_crc_frames_with_random_payloads_never_raise(kind, version, payload, sequence):
    from cobs import cobs

    decoder = p.FrameDecoder()
    frames = decoder.feed(cobs.encode(p.frame_bytes(kind, sequence, payload, version)) + b"\x00")
    assert len(frames) + decoder.stats.errors == 1
    if frames:  # whatever parsed survives a round trip (reserved bytes are ignored, so re-encoding may differ there)
        again = p.decode(p.encode(frames[0].message, sequence))
        assert len(again) == 1 and again[0].message == frames[0].message


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_fuzz_mutated_valid_streams_never_raise_and_never_accept_a_changed_frame(data):
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    messages = sample_messages(rng)
    stream = bytearray(b"".join(p.encode(message, i) for i, message in enumerate(messages)))
    for _ in range(data.draw(st.integers(1, 6))):
        position = data.draw(st.integers(0, len(stream) - 1))
        operation = data.draw(st.sampled_from(["flip", "drop", "insert"]))
        if operation == "flip":
            stream[position] ^= data.draw(st.integers(1, 255))
        elif operation == "drop":
            del stream[position]
        else:
            stream[position:position] = data.draw(st.binary(min_size=1, max_size=8))
    frames = p.FrameDecoder().feed(bytes(stream))
    for frame in frames:
        if frame.sequence < len(messages):
            assert frame.message == messages[frame.sequence]


def test_bad_messages_to_encode_name_the_field():
    with pytest.raises(ValueError, match="psd must be int16"):
        p.Telemetry(0, [1], [1], np.zeros((2, 4), np.float64))
    with pytest.raises(ValueError, match="psd must be a 2-D"):
        p.Telemetry(0, [1], [1], np.zeros(4, np.int16))
    with pytest.raises(ValueError, match="led_enable_mask must be in"):
        p.encode(p.Command([0.0], led_enable_mask=1 << 16), 0)
    with pytest.raises(ValueError, match="sequence must be in"):
        p.encode(p.Heartbeat(0), 2**32)
    with pytest.raises(ValueError, match="device_id must be at most 255 bytes"):
        p.encode(p.Info("x" * 256, "", [1], 2), 0)
    with pytest.raises(ValueError, match="encoder_counts values do not fit int32"):
        p.Telemetry(0, [2**31], [1], np.zeros((0, 4), np.int16))
    with pytest.raises(TypeError, match="not a protocol message"):
        p.encode("hello", 0)  # type: ignore[arg-type]


def golden_entries():
    """The vectors stored in tests/data/protocol_golden.json (run this module to rewrite it)."""
    psd_raw = [[1, -1, 32767, -32768], [0, 256, 512, 1024]]
    valid = [
        ("hello", "hello", 0, {"host": "psdtrace 0.1.0"}),
        ("info", "info", 0, {"device_id": "psdtrace-emulator", "firmware_version": "1.0.0",
                             "encoder_counts_per_revolution": [2000, 2000, 2000], "force_channel_count": 2,
                             "psd_channel_count": 4, "led_slot_count": 1, "psd_format": 0, "psd_adc_bits": 16,
                             "force_adc_bits": 24, "psd_samples_per_telemetry": 2, "control_rate": 1000.0,
                             "psd_sample_rate": 2000.0, "psd_samples_per_slot": 0, "led_modulation_frequency": 0.0}),
        ("telemetry_raw", "telemetry", 1, {"device_time_us": 1000000, "encoder_counts": [0, -1234, 56789],
                                           "force_adc": [-8388608, 8388607], "psd": psd_raw, "psd_dtype": "int16",
                                           "led_slot": 0, "status": 1, "psd_first_sample": 2000}),
        ("telemetry_amplitudes", "telemetry", 2, {"device_time_us": 1001000, "encoder_counts": [1, -1233, 56790],
                                                  "force_adc": [100, -100], "psd": [[0.5, 0.25, -1.0, 2.0]],
                                                  "psd_dtype": "float32", "led_slot": 1, "status": 1, "psd_first_sample": 3}),
        ("command", "command", 1, {"joint_velocity": [0.0, -0.5, 1.25], "led_enable_mask": 1, "reference_sequence": 1}),
        ("stop_force_limit", "stop", 3, {"reason": 2}),
        ("heartbeat", "heartbeat", 4, {"sender_time_us": 123456789}),
        ("error_long_text", "error", 5, {"code": 1, "text": "protocol version 2 is not supported " + "." * 264}),
    ]
    entries = {"protocol_version": p.PROTOCOL_VERSION, "valid": [], "invalid": []}
    for name, kind, sequence, fields_ in valid:
        wire = p.encode(message_from_json({"type": kind, "fields": fields_}), sequence)
        entries["valid"].append({"name": name, "type": kind, "sequence": sequence, "fields": fields_, "wire_hex": wire.hex()})
    from cobs import cobs

    heartbeat = p.frame_bytes(int(p.MessageType.HEARTBEAT), 4, struct.pack("<Q", 123456789))
    bad_crc = heartbeat[:-1] + bytes([heartbeat[-1] ^ 0x01])
    invalid = [
        ("bad_crc", "crc_errors", cobs.encode(bad_crc) + b"\x00"),
        ("other_version", "bad_versions", cobs.encode(p.frame_bytes(int(p.MessageType.HEARTBEAT), 4, struct.pack("<Q", 1), version=2)) + b"\x00"),
        ("unknown_type", "unknown_types", cobs.encode(p.frame_bytes(0x42, 4, b"")) + b"\x00"),
        ("bad_cobs", "cobs_errors", b"\x05\x01\x02\x00"),
        ("payload_length_field_wrong", "length_errors", cobs.encode(bytes([1, 6, 9, 0, 4, 0, 0, 0]) + bytes(8) + b"\x00\x00\x00\x00") + b"\x00"),
    ]
    for name, counter, wire in invalid:
        entries["invalid"].append({"name": name, "counter": counter, "wire_hex": wire.hex()})
    return entries


def test_golden_file_is_what_the_generator_writes():
    assert json.loads(GOLDEN.read_text(encoding="utf-8")) == golden_entries()


if __name__ == "__main__":  # rewrite the golden file (only when the protocol version changes)
    GOLDEN.write_text(json.dumps(golden_entries(), indent=1) + "\n", encoding="utf-8")


def test_the_byte_examples_in_docs_protocol_md_are_golden_vectors():
    import re

    text = (Path(__file__).resolve().parents[2] / "docs" / "protocol.md").read_text(encoding="utf-8")
    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))
    valid = {bytes.fromhex(e["wire_hex"]) for e in golden["valid"]}
    invalid = {bytes.fromhex(e["wire_hex"]) for e in golden["invalid"]}
    examples = []
    for block in re.findall(r"```\n(.*?)```", text, flags=re.S):
        lines = block.splitlines()
        for i, line in enumerate(lines):
            if re.fullmatch(r"wire\s+[0-9a-f ]+", line):
                hex_text = line[4:]
                for more in lines[i + 1:]:
                    if not re.fullmatch(r"\s+[0-9a-f ]+", more):
                        break
                    hex_text += more
                examples.append(bytes.fromhex(hex_text))
    assert len(examples) == 4 and all(example in valid for example in examples)
    rejected = [bytes.fromhex(h) for h in re.findall(r"^\| `([0-9a-f ]+)` \|", text, flags=re.M)]
    assert len(rejected) == 4 and all(example in invalid for example in rejected)
