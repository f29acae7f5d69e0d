/* Seeded fuzz of the receiver on its own (run plain and under ASan/UBSan): a stream of intact
 * frames (every message type, J and F random, both PSD formats) and random or mutated chunks,
 * fed byte by byte. Invariants: every non-empty chunk is counted exactly once (a frame or one
 * error), every intact frame is accepted with its payload, every accepted frame unpacks, and
 * nothing reads or writes out of bounds. Usage: test_device_fuzz [frames] [seed]. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "psdtrace_device.h"

static uint64_t state;
static uint32_t next(void) { /* xorshift64* */
  state ^= state >> 12;
  state ^= state << 25;
  state ^= state >> 27;
  return (uint32_t)((state * 2685821657736338717ull) >> 32);
}
static uint32_t below(uint32_t n) { return n ? next() % n : 0; }

static uint8_t wire[PSDTRACE_ENCODED_SIZE(70000)];
static int16_t raw[4 * 200];
static float amplitude[4 * 200];

static size_t random_frame(uint32_t sequence, uint8_t *type_out) {
  uint8_t type = (uint8_t)(1 + below(7));
  uint8_t text[300];
  size_t j;
  for (j = 0; j < sizeof text; ++j) text[j] = (uint8_t)next();
  *type_out = type;
  switch (type) {
    case PSDTRACE_HELLO: {
      psdtrace_hello m;
      m.host = text;
      m.host_length = (uint8_t)below(256);
      return psdtrace_encode_message(type, &m, sequence, wire, sizeof wire);
    }
    case PSDTRACE_INFO: {
      psdtrace_info m;
      memset(&m, 0, sizeof m);
      m.joint_count = (uint8_t)below(PSDTRACE_DEVICE_MAX_JOINTS + 1);
      for (j = 0; j < m.joint_count; ++j) m.encoder_counts_per_revolution[j] = next();
      m.device_id = text;
      m.device_id_length = (uint8_t)below(256);
      m.firmware_version = text + 10;
      m.firmware_version_length = (uint8_t)below(40);
      m.control_rate = 1000.0;
      return psdtrace_encode_message(type, &m, sequence, wire, sizeof wire);
    }
    case PSDTRACE_TELEMETRY: {
      psdtrace_telemetry m;
      memset(&m, 0, sizeof m);
      m.joint_count = (uint8_t)below(PSDTRACE_DEVICE_MAX_JOINTS + 1);
      m.force_channel_count = (uint8_t)below(PSDTRACE_DEVICE_MAX_FORCE_CHANNELS + 1);
      m.psd_format = (uint8_t)below(2);
      m.psd_row_count = (uint16_t)below(200);
      m.psd_channel_count = (uint8_t)below(5);
      for (j = 0; j < 4 * 200; ++j) {
        raw[j] = (int16_t)next();
        amplitude[j] = (float)(int32_t)next() * 1e-6f;
      }
      m.psd_raw = raw;
      m.psd_amplitude = amplitude;
      for (j = 0; j < m.joint_count; ++j) m.encoder_counts[j] = (int32_t)next();
      m.device_time_us = next();
      return psdtrace_encode_message(type, &m, sequence, wire, sizeof wire);
    }
    case PSDTRACE_COMMAND: {
      psdtrace_command m;
      memset(&m, 0, sizeof m);
      m.joint_count = (uint8_t)below(PSDTRACE_DEVICE_MAX_JOINTS + 1);
      for (j = 0; j < m.joint_count; ++j) m.joint_velocity[j] = (double)(int32_t)next() * 1e-3;
      m.reference_sequence = next();
      return psdtrace_encode_message(type, &m, sequence, wire, sizeof wire);
    }
    case PSDTRACE_STOP: {
      psdtrace_stop m;
      m.reason = (uint8_t)next();
      return psdtrace_encode_message(type, &m, sequence, wire, sizeof wire);
    }
    case PSDTRACE_HEARTBEAT: {
      psdtrace_heartbeat m;
      m.sender_time_us = next();
      return psdtrace_encode_message(type, &m, sequence, wire, sizeof wire);
    }
    default: {
      psdtrace_error m;
      m.code = (uint16_t)next();
      m.text = text;
      m.text_length = (uint16_t)below(300);
      return psdtrace_encode_message(type, &m, sequence, wire, sizeof wire);
    }
  }
}

static int unpack_ok(const psdtrace_frame *f) {
  union {
    psdtrace_hello a;
    psdtrace_info b;
    psdtrace_telemetry c;
    psdtrace_command d;
    psdtrace_stop e;
    psdtrace_heartbeat g;
    psdtrace_error h;
  } m;
  if (f->stored_length < f->payload_length) return 1; /* not kept: nothing to unpack */
  switch (f->message_type) {
    case PSDTRACE_HELLO: return psdtrace_unpack_hello(f->payload, f->payload_length, &m.a) == PSDTRACE_OK;
    case PSDTRACE_INFO: return psdtrace_unpack_info(f->payload, f->payload_length, &m.b) != PSDTRACE_E_LENGTH;
    case PSDTRACE_TELEMETRY: return psdtrace_unpack_telemetry(f->payload, f->payload_length, &m.c) != PSDTRACE_E_LENGTH;
    case PSDTRACE_COMMAND: return psdtrace_unpack_command(f->payload, f->payload_length, &m.d) != PSDTRACE_E_LENGTH;
    case PSDTRACE_STOP: return psdtrace_unpack_stop(f->payload, f->payload_length, &m.e) == PSDTRACE_OK;
    case PSDTRACE_HEARTBEAT: return psdtrace_unpack_heartbeat(f->payload, f->payload_length, &m.g) == PSDTRACE_OK;
    case PSDTRACE_ERROR: return psdtrace_unpack_error(f->payload, f->payload_length, &m.h) == PSDTRACE_OK;
    default: return 0;
  }
}

int main(int argc, char **argv) {
  long frames = argc > 1 ? atol(argv[1]) : 1000000;
  unsigned long seed = argc > 2 ? strtoul(argv[2], NULL, 10) : 1;
  static psdtrace_receiver rx;
  psdtrace_frame frame;
  uint64_t chunks = 0, intact = 0, accepted = 0, intact_accepted = 0, bad_unpack = 0;
  long i;
  size_t k, n;
  uint32_t sequence = 0;
  state = 0x9E3779B97F4A7C15ull ^ seed;
  psdtrace_receiver_init(&rx);
  for (i = 0; i < frames; ++i) {
    uint8_t type;
    uint32_t u = below(100);
    int is_intact = 0, got = 0;
    sequence += 1 + (below(10) == 0 ? below(5) : 0);
    if (u < 40) { /* intact */
      n = random_frame(sequence, &type) - 1; /* without its delimiter */
      is_intact = 1;
    } else if (u < 80) { /* mutated: flips, drops, inserts (zeros included: they split chunks) */
      uint32_t m, mutations = 1 + below(3);
      n = random_frame(sequence, &type) - 1;
      for (m = 0; m < mutations && n > 0; ++m) {
        size_t at = below((uint32_t)n);
        switch (below(4)) {
          case 0: wire[at] ^= (uint8_t)(1u << below(8)); break;
          case 1: memmove(wire + at, wire + at + 1, n - at - 1); n--; break;
          case 2: memmove(wire + at + 1, wire + at, n - at); wire[at] = (uint8_t)next(); n++; break;
          default: n = at; break;
        }
      }
    } else if (u < 99) { /* random bytes */
      n = below(300);
      for (k = 0; k < n; ++k) wire[k] = (uint8_t)next();
    } else { /* a long run: oversize now and then */
      n = below(10) == 0 ? PSDTRACE_DEVICE_MAX_ENCODED_FRAME + below(3) : below(2000);
      for (k = 0; k < n; ++k) wire[k] = (uint8_t)(1 + below(255));
    }
    wire[n++] = 0;
    /* expected chunk count: non-empty runs between zeros (the previous chunk ended with 0x00) */
    for (k = 0; k < n; ++k) {
      if (wire[k] != 0 && (k == 0 || wire[k - 1] == 0)) chunks++;
    }
    for (k = 0; k < n; ++k) {
      if (psdtrace_receiver_push(&rx, wire[k], &frame)) {
        accepted++;
        got++;
        if (!unpack_ok(&frame)) bad_unpack++;
      }
    }
    if (is_intact) {
      intact++;
      if (got == 1) intact_accepted++;
    }
  }
  {
    uint64_t counted = (uint64_t)rx.stats.frames + psdtrace_decoder_errors(&rx.stats);
    int ok = counted == chunks && accepted == rx.stats.frames && intact_accepted == intact && bad_unpack == 0;
    printf("%ld fuzz frames (seed %lu): %llu chunks, %llu accepted (%llu intact), errors: oversize %u cobs %u "
           "length %u crc %u version %u type %u\n",
           frames, seed, (unsigned long long)chunks, (unsigned long long)accepted, (unsigned long long)intact,
           (unsigned)rx.stats.oversize, (unsigned)rx.stats.cobs_errors, (unsigned)rx.stats.length_errors,
           (unsigned)rx.stats.crc_errors, (unsigned)rx.stats.bad_versions, (unsigned)rx.stats.unknown_types);
    if (!ok) {
      printf("FAIL counted %llu of %llu chunks, intact accepted %llu of %llu, bad unpack %llu\n",
             (unsigned long long)counted, (unsigned long long)chunks, (unsigned long long)intact_accepted,
             (unsigned long long)intact, (unsigned long long)bad_unpack);
      return 1;
    }
  }
  return 0;
}
