"""Differential fuzz: the C device receiver (through ctypes) against the host's FrameDecoder.

A seeded stream of random and mutated frames (10^6 segments drawn from 10^5 generated ones: intact
frames of every type, frames mutated before or after the CRC, foreign versions and types, short
frames, garbage, lost delimiters, oversize runs) is fed to both: the C receiver byte by byte, the
Python decoder in random chunks. Both must accept the same frames (sequence, type, payload) and
end with the same counters. Run by ctest:

    python fuzz_against_host.py --library libpsdtrace_device_host.so --protocol .../protocol.py \
        --frames 1000000 --seed 1

protocol.py is loaded from its file so that the test needs numpy and cobs only (not the built
extension). Exit 0 and a last line 'N passed, 0 failed' when they agree.
"""

from __future__ import annotations

import argparse
import ctypes
import importlib.util
import random
import struct
import sys
import time
import zlib

import numpy as np

STAT_NAMES = ("frames", "bytes", "oversize", "cobs_errors", "length_errors", "crc_errors", "bad_versions",
              "unknown_types", "sequence_gaps", "sequence_resets", "last_bad_version", "last_unknown_type")


def load_protocol(path: str):
    spec = importlib.util.spec_from_file_location("psdtrace_protocol_under_test", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


class CReceiver:
    def __init__(self, library: str):
        lib = ctypes.CDLL(library)
        lib.psdtrace_host_receiver_size.restype = ctypes.c_size_t
        lib.psdtrace_host_rx_payload_max.restype = ctypes.c_size_t
        self.payload_max = int(lib.psdtrace_host_rx_payload_max())
        lib.psdtrace_host_feed.restype = ctypes.c_size_t
        lib.psdtrace_host_feed.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t]
        lib.psdtrace_host_receiver_init.argtypes = [ctypes.c_void_p]
        lib.psdtrace_host_stats.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        self.lib = lib
        self.state = ctypes.create_string_buffer(lib.psdtrace_host_receiver_size())
        lib.psdtrace_host_receiver_init(self.state)

    def feed(self, data: bytes, capacity: int) -> np.ndarray:
        records = np.zeros((capacity, 4), np.uint32)
        n = self.lib.psdtrace_host_feed(self.state, data, len(data), records.ctypes.data, capacity)
        if n > capacity:
            raise AssertionError(f"more frames accepted ({n}) than records ({capacity})")
        return records[:n]

    def stats(self) -> dict:
        out = np.zeros(12, np.int64)
        self.lib.psdtrace_host_stats(self.state, out.ctypes.data)
        return dict(zip(STAT_NAMES, (int(v) for v in out)))


def random_messages(p, rng: random.Random, nprng: np.random.Generator):
    """A pool of (type, payload) of every message type, J and F from 0 to 8, both PSD formats."""
    pool = []
    for _ in range(400):
        joints, forces = rng.randint(0, 8), rng.randint(0, 8)
        rows, channels = rng.choice([0, 1, 2, 5, 10, 10, 100]), rng.choice([0, 1, 4])
        kind = rng.randrange(8)
        if kind == 0:
            message = p.Hello(host="h" * rng.choice([0, 1, 14, 255]))
        elif kind == 1:
            message = p.Info(device_id="d" * rng.randint(0, 30), firmware_version="f" * rng.randint(0, 30),
                             encoder_counts_per_revolution=nprng.integers(0, 2**32, joints, dtype=np.uint32),
                             force_channel_count=forces, control_rate=float(nprng.uniform(1, 1e4)))
        elif kind in (2, 3):
            psd = (nprng.integers(-2**15, 2**15, (rows, channels), dtype=np.int16) if kind == 2
                   else nprng.standard_normal((rows, channels)).astype(np.float32))
            message = p.Telemetry(device_time_us=int(nprng.integers(0, 2**63)), encoder_counts=nprng.integers(-2**31, 2**31, joints, dtype=np.int32),
                                  force_adc=nprng.integers(-2**23, 2**23, forces, dtype=np.int32), psd=psd,
                                  led_slot=rng.randrange(4), status=rng.randrange(16), psd_first_sample=int(nprng.integers(0, 2**63)))
        elif kind == 4:
            message = p.Command(joint_velocity=nprng.standard_normal(joints), led_enable_mask=rng.randrange(65536),
                                reference_sequence=rng.randrange(2**32))
        elif kind == 5:
            message = p.Stop(reason=rng.randrange(256))
        elif kind == 6:
            message = p.Heartbeat(sender_time_us=rng.randrange(2**64))
        else:
            message = p.Error(code=rng.randrange(65536), text="e" * rng.choice([0, 1, 10, 300]))
        pool.append((int(message.TYPE), p.encode_payload(message)))
    return pool


def frame_raw(type_: int, sequence: int, payload: bytes, version: int = 1) -> bytes:
    header = struct.pack("<BBHI", version, type_, len(payload), sequence & 0xFFFFFFFF)
    return header + payload + struct.pack("<I", zlib.crc32(header + payload))


def build_segments(p, frames: int, seed: int):
    """``frames`` segments (random and mutated frames, garbage, each with what follows it)."""
    from cobs import cobs

    rng = random.Random(seed)
    nprng = np.random.default_rng(seed)
    pool = random_messages(p, rng, nprng)
    encoded_pool = [cobs.encode(frame_raw(t, 0, payload)) for t, payload in pool]
    parts = []
    sequence = rng.randrange(2**32)
    garbage = bytes(nprng.integers(0, 256, 1 << 20, dtype=np.uint8))
    for _ in range(frames):
        sequence += rng.choice((1, 1, 1, 1, 2, 5, 0, -3, 2**31))
        u = rng.random()
        t, payload = pool[rng.randrange(len(pool))]
        if u < 0.30:  # intact
            parts.append(cobs.encode(frame_raw(t, sequence, payload)))
        elif u < 0.45:  # header/payload mutated, CRC recomputed: reaches version, type, layout checks
            raw = bytearray(frame_raw(t, sequence, payload)[:-4])
            for _ in range(rng.randint(1, 3)):
                position = rng.randrange(min(len(raw), 32) if rng.random() < 0.7 else len(raw))
                raw[position] = rng.randrange(256) if rng.random() < 0.5 else raw[position] ^ (1 << rng.randrange(8))
            if rng.random() < 0.3:  # payload_length follows a cut or an extension
                raw = raw[:rng.randrange(8, len(raw) + 1)] + bytes(rng.randrange(3))
                raw[2:4] = struct.pack("<H", (len(raw) - 8) & 0xFFFF)
            body = bytes(raw)
            parts.append(cobs.encode(body + struct.pack("<I", zlib.crc32(body))))
        elif u < 0.65:  # wire bytes mutated: flips, drops, inserts, truncation
            wire = bytearray(encoded_pool[rng.randrange(len(encoded_pool))] if rng.random() < 0.3
                             else cobs.encode(frame_raw(t, sequence, payload)))
            for _ in range(rng.randint(1, 3)):
                action = rng.randrange(4)
                position = rng.randrange(len(wire))
                if action == 0:
                    wire[position] ^= 1 << rng.randrange(8)
                elif action == 1 and len(wire) > 1:
                    del wire[position]
                elif action == 2:
                    wire.insert(position, rng.randrange(256))
                else:
                    del wire[position:]
                if not wire:
                    break
            parts.append(bytes(wire))
        elif u < 0.75:  # foreign version or unknown type, valid CRC
            version = rng.randrange(256) if rng.random() < 0.5 else 1
            kind = t if version != 1 else rng.choice([0, 8, 9, 0x42, 255])
            parts.append(cobs.encode(frame_raw(kind, sequence, payload, version)))
        elif u < 0.90:  # random bytes (zeros included: they split the chunk)
            start = rng.randrange(len(garbage) - 300)
            parts.append(garbage[start:start + rng.randint(0, 300)])
        elif u < 0.97:  # short frames: fewer than 12 decoded bytes, or none
            parts.append(cobs.encode(bytes(nprng.integers(0, 256, rng.randint(0, 13), dtype=np.uint8))))
        elif u < 0.9999:  # a delimiter lost: this frame merges with the next
            parts.append(cobs.encode(frame_raw(t, sequence, payload)))
            continue
        else:  # an oversize run
            parts.append(bytes(nprng.integers(1, 256, rng.choice([65806, 65807, 70000]), dtype=np.uint8)))
        parts.append(b"\x00" * (1 if rng.random() < 0.95 else rng.randint(2, 3)))
    segments, segment = [], []
    for part in parts:  # one segment = one generated frame and its delimiter(s), if any
        segment.append(part)
        if part.startswith(b"\x00") and part.strip(b"\x00") == b"":
            segments.append(b"".join(segment))
            segment = []
    if segment:
        segments.append(b"".join(segment))
    return segments


def build_stream(p, frames: int, seed: int, distinct: int = 100_000) -> bytes:
    """A stream of ``frames`` segments drawn (seeded) from ``distinct`` generated ones: every
    draw lands in another context (the segment before it may lack its delimiter), and the
    sequence numbers jump, repeat and go back as the draws fall."""
    segments = build_segments(p, min(frames, distinct), seed)
    if frames <= len(segments):
        return b"".join(segments)
    picks = np.random.default_rng(seed + 7).integers(0, len(segments), frames)
    return b"".join([segments[i] for i in picks])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", required=True)
    parser.add_argument("--protocol", required=True)
    parser.add_argument("--frames", type=int, default=1_000_000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    p = load_protocol(args.protocol)
    started, cpu = time.perf_counter(), time.process_time()
    stream = build_stream(p, args.frames, args.seed)
    built = time.perf_counter()
    receiver = CReceiver(args.library)
    decoder = p.FrameDecoder()
    rng = random.Random(args.seed + 1)
    position, failures = 0, 0
    c_records, py_records = [], []
    # in pieces: the C receiver takes each piece byte by byte, the host decoder in random chunks
    while position < len(stream):
        piece = stream[position:position + (1 << 22)]
        position += len(piece)
        c_records.append(receiver.feed(piece, len(piece) // 12 + 1))
        offset = 0
        while offset < len(piece):
            size = rng.choice((1, 7, 64, 1000, 1 << 16))
            for frame in decoder.feed(piece[offset:offset + size]):
                raw = p.cobs.decode(frame.wire[:-1])
                length = len(raw) - 12  # a payload beyond the C build's buffer: accepted, not kept
                kept = zlib.crc32(raw[8:-4]) if length <= receiver.payload_max else 0xFFFFFFFF
                py_records.append((frame.sequence, raw[1], length, kept))
            offset += size
    fed = time.perf_counter()
    c = np.concatenate(c_records) if c_records else np.zeros((0, 4), np.uint32)
    py = np.array(py_records, dtype=np.uint32).reshape(-1, 4)
    if c.shape != py.shape or not np.array_equal(c, py):
        failures += 1
        first = next((i for i in range(min(len(c), len(py))) if not np.array_equal(c[i], py[i])), min(len(c), len(py)))
        print(f"FAIL accepted frames differ: C {len(c)}, host {len(py)}, first difference at frame {first}")
    c_stats = receiver.stats()
    host = decoder.stats.as_dict()
    for name in STAT_NAMES:
        want = host[name]
        if name.startswith("last_"):
            want = -1 if want is None else want
        else:  # the C counters are uint32 (modulo 2^32)
            want &= 0xFFFFFFFF
        if c_stats[name] != want:
            failures += 1
            print(f"FAIL {name}: C {c_stats[name]}, host {want}")
    kinds = {name: host[name] for name in STAT_NAMES[:10]}
    print(f"{args.frames} fuzz frames, {len(stream)} bytes, seed {args.seed}: {kinds}")
    print(f"build {built - started:.1f} s, feed {fed - built:.1f} s (wall; {time.process_time() - cpu:.1f} s CPU)")
    if min(host["frames"], host["cobs_errors"], host["length_errors"], host["crc_errors"], host["bad_versions"],
           host["unknown_types"], host["oversize"], host["sequence_gaps"], host["sequence_resets"]) == 0 and args.frames >= 10000:
        failures += 1
        print("FAIL the stream did not reach every counter")
    print(f"{1 if not failures else 0} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
