"""Writes tests/data/protocol_golden.json as C (golden_vectors.h) for test_device_golden.c.

Usage: python gen_golden.py protocol_golden.json golden_vectors.h. Plain stdlib: it runs at
build time, before the psdtrace package exists.
"""

import json
import struct
import sys

COUNTERS = {"oversize", "cobs_errors", "length_errors", "crc_errors", "bad_versions", "unknown_types"}
TYPES = {"hello": 1, "info": 2, "telemetry": 3, "command": 4, "stop": 5, "heartbeat": 6, "error": 7}


def c_bytes(data: bytes) -> str:
    return "{" + ", ".join(f"0x{b:02x}" for b in data) + ("" if data else "0") + "}"


def c_string(text: str):
    data = text.encode("utf-8")
    return '"' + "".join(f"\\{b:03o}" for b in data) + '"', len(data)


def c_double(value: float) -> str:
    bits = struct.unpack("<Q", struct.pack("<d", float(value)))[0]
    return f"from_bits(0x{bits:016x}ull)"


def c_float(value: float) -> str:
    bits = struct.unpack("<I", struct.pack("<f", float(value)))[0]
    return f"from_bits32(0x{bits:08x}u)"


def build(index: int, vector: dict, out: list) -> None:
    kind, fields = vector["type"], vector["fields"]
    lines = [f"static void build_{index}(message *m) {{", "  memset(m, 0, sizeof *m);"]
    if kind == "hello":
        text, n = c_string(fields["host"])
        lines += [f"  m->hello.host = (const uint8_t *){text};", f"  m->hello.host_length = {n};"]
    elif kind == "info":
        counts = fields["encoder_counts_per_revolution"]
        did, nd = c_string(fields["device_id"])
        fw, nf = c_string(fields["firmware_version"])
        lines += [f"  m->info.joint_count = {len(counts)};"]
        lines += [f"  m->info.encoder_counts_per_revolution[{j}] = {c}u;" for j, c in enumerate(counts)]
        for key in ("force_channel_count", "psd_channel_count", "led_slot_count", "psd_format", "psd_adc_bits",
                    "force_adc_bits", "psd_samples_per_telemetry", "psd_samples_per_slot"):
            lines.append(f"  m->info.{key} = {int(fields[key])};")
        for key in ("control_rate", "psd_sample_rate", "led_modulation_frequency"):
            lines.append(f"  m->info.{key} = {c_double(fields[key])};")
        lines += [f"  m->info.device_id = (const uint8_t *){did};", f"  m->info.device_id_length = {nd};",
                  f"  m->info.firmware_version = (const uint8_t *){fw};", f"  m->info.firmware_version_length = {nf};"]
    elif kind == "telemetry":
        psd = fields["psd"]
        rows, channels = len(psd), (len(psd[0]) if psd else 0)
        flat = [v for row in psd for v in row]
        raw = fields["psd_dtype"] == "int16"
        values = ", ".join(str(int(v)) for v in flat) if raw else ", ".join(c_float(v) for v in flat)
        ctype = "int16_t" if raw else "float"
        out.append(f"static {ctype} psd_{index}[{max(1, len(flat))}];")
        lines += [f"  {{ const {ctype} v[] = {{{values or '0'}}}; memcpy(psd_{index}, v, sizeof v); }}" if flat else ""]
        lines += [f"  m->telemetry.device_time_us = {int(fields['device_time_us'])}ull;",
                  f"  m->telemetry.psd_first_sample = {int(fields['psd_first_sample'])}ull;",
                  f"  m->telemetry.joint_count = {len(fields['encoder_counts'])};",
                  f"  m->telemetry.force_channel_count = {len(fields['force_adc'])};",
                  f"  m->telemetry.psd_format = {0 if raw else 1};",
                  f"  m->telemetry.led_slot = {int(fields['led_slot'])};",
                  f"  m->telemetry.psd_row_count = {rows};", f"  m->telemetry.psd_channel_count = {channels};",
                  f"  m->telemetry.status = {int(fields['status'])};"]
        lines += [f"  m->telemetry.encoder_counts[{j}] = {int(c)};" for j, c in enumerate(fields["encoder_counts"])]
        lines += [f"  m->telemetry.force_adc[{j}] = {int(c)};" for j, c in enumerate(fields["force_adc"])]
        lines.append(f"  m->telemetry.{'psd_raw' if raw else 'psd_amplitude'} = psd_{index};")
    elif kind == "command":
        velocity = fields["joint_velocity"]
        lines += [f"  m->command.joint_count = {len(velocity)};",
                  f"  m->command.led_enable_mask = {int(fields['led_enable_mask'])};",
                  f"  m->command.reference_sequence = {int(fields['reference_sequence'])}u;"]
        lines += [f"  m->command.joint_velocity[{j}] = {c_double(v)};" for j, v in enumerate(velocity)]
    elif kind == "stop":
        lines.append(f"  m->stop.reason = {int(fields['reason'])};")
    elif kind == "heartbeat":
        lines.append(f"  m->heartbeat.sender_time_us = {int(fields['sender_time_us'])}ull;")
    elif kind == "error":
        text, n = c_string(fields["text"])
        lines += [f"  m->error.code = {int(fields['code'])};", f"  m->error.text = (const uint8_t *){text};",
                  f"  m->error.text_length = {n};"]
    else:
        raise SystemExit(f"unknown message type {kind!r} in the golden vectors")
    lines.append("}")
    out.extend(lines)


def main() -> None:
    source, target = sys.argv[1], sys.argv[2]
    with open(source, encoding="utf-8") as handle:
        golden = json.load(handle)
    out = ["/* generated by tests/device/gen_golden.py from tests/data/protocol_golden.json: do not edit */", ""]
    table = []
    for index, vector in enumerate(golden["valid"]):
        wire = bytes.fromhex(vector["wire_hex"])
        out.append(f"static const uint8_t wire_{index}[] = {c_bytes(wire)};")
        build(index, vector, out)
        table.append(f'  {{"{vector["name"]}", {TYPES[vector["type"]]}, {int(vector["sequence"])}u, wire_{index}, '
                     f"sizeof wire_{index}, build_{index}}},")
    out += ["static const valid_vector valid_vectors[] = {", *table, "};", ""]
    table = []
    for index, vector in enumerate(golden["invalid"]):
        if vector["counter"] not in COUNTERS:
            raise SystemExit(f"unknown counter {vector['counter']!r} in the golden vectors")
        wire = bytes.fromhex(vector["wire_hex"])
        out.append(f"static const uint8_t bad_{index}[] = {c_bytes(wire)};")
        table.append(f'  {{"{vector["name"]}", "{vector["counter"]}", bad_{index}, sizeof bad_{index}}},')
    out += ["static const invalid_vector invalid_vectors[] = {", *table, "};", ""]
    with open(target, "w", encoding="utf-8") as handle:
        handle.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
