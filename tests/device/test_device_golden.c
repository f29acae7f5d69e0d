/* Every golden vector of tests/data/protocol_golden.json, both directions: the fields packed and
 * encoded give the wire bytes; the wire bytes fed byte by byte give one frame whose unpacked
 * fields are the vector's; each rejected vector is counted once, under its counter. */
#include <stdio.h>
#include <string.h>

#include "psdtrace_device.h"

typedef union {
  psdtrace_hello hello;
  psdtrace_info info;
  psdtrace_telemetry telemetry;
  psdtrace_command command;
  psdtrace_stop stop;
  psdtrace_heartbeat heartbeat;
  psdtrace_error error;
} message;

typedef struct {
  const char *name;
  uint8_t type;
  uint32_t sequence;
  const uint8_t *wire;
  size_t wire_length;
  void (*build)(message *);
} valid_vector;

typedef struct {
  const char *name;
  const char *counter;
  const uint8_t *wire;
  size_t wire_length;
} invalid_vector;

static double from_bits(uint64_t bits) {
  double value;
  memcpy(&value, &bits, sizeof value);
  return value;
}

static float from_bits32(uint32_t bits) {
  float value;
  memcpy(&value, &bits, sizeof value);
  return value;
}

#include "golden_vectors.h"

static int failures = 0;
#define CHECK(condition, name)                                                       \
  do {                                                                               \
    if (!(condition)) {                                                              \
      printf("FAIL %s: %s (%s:%d)\n", name, #condition, __FILE__, __LINE__);        \
      failures++;                                                                    \
    }                                                                                \
  } while (0)

static int same_bytes(const uint8_t *a, size_t na, const uint8_t *b, size_t nb) {
  return na == nb && (na == 0 || memcmp(a, b, na) == 0);
}

static int same_double(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* the unpacked message equals the built one, field by field */
static void check_fields(const valid_vector *v, const message *want, const message *got) {
  size_t j;
  switch (v->type) {
    case PSDTRACE_HELLO:
      CHECK(same_bytes(want->hello.host, want->hello.host_length, got->hello.host, got->hello.host_length), v->name);
      break;
    case PSDTRACE_INFO: {
      const psdtrace_info *a = &want->info, *b = &got->info;
      CHECK(a->joint_count == b->joint_count && a->force_channel_count == b->force_channel_count, v->name);
      CHECK(a->psd_channel_count == b->psd_channel_count && a->led_slot_count == b->led_slot_count, v->name);
      CHECK(a->psd_format == b->psd_format && a->psd_adc_bits == b->psd_adc_bits, v->name);
      CHECK(a->force_adc_bits == b->force_adc_bits && a->psd_samples_per_telemetry == b->psd_samples_per_telemetry, v->name);
      CHECK(a->psd_samples_per_slot == b->psd_samples_per_slot, v->name);
      CHECK(same_double(a->control_rate, b->control_rate) && same_double(a->psd_sample_rate, b->psd_sample_rate), v->name);
      CHECK(same_double(a->led_modulation_frequency, b->led_modulation_frequency), v->name);
      for (j = 0; j < a->joint_count; ++j) {
        CHECK(a->encoder_counts_per_revolution[j] == b->encoder_counts_per_revolution[j], v->name);
      }
      CHECK(same_bytes(a->device_id, a->device_id_length, b->device_id, b->device_id_length), v->name);
      CHECK(same_bytes(a->firmware_version, a->firmware_version_length, b->firmware_version,
                       b->firmware_version_length), v->name);
      break;
    }
    case PSDTRACE_TELEMETRY: {
      const psdtrace_telemetry *a = &want->telemetry, *b = &got->telemetry;
      size_t values = (size_t)a->psd_row_count * a->psd_channel_count;
      CHECK(a->device_time_us == b->device_time_us && a->psd_first_sample == b->psd_first_sample, v->name);
      CHECK(a->joint_count == b->joint_count && a->force_channel_count == b->force_channel_count, v->name);
      CHECK(a->psd_format == b->psd_format && a->led_slot == b->led_slot && a->status == b->status, v->name);
      CHECK(a->psd_row_count == b->psd_row_count && a->psd_channel_count == b->psd_channel_count, v->name);
      for (j = 0; j < a->joint_count; ++j) CHECK(a->encoder_counts[j] == b->encoder_counts[j], v->name);
      for (j = 0; j < a->force_channel_count; ++j) CHECK(a->force_adc[j] == b->force_adc[j], v->name);
      for (j = 0; j < values; ++j) {
        if (a->psd_format == PSDTRACE_PSD_RAW_INT16) {
          CHECK(a->psd_raw[j] == psdtrace_read_i16le(b->psd_wire + 2 * j), v->name);
        } else {
          float x = psdtrace_read_f32le(b->psd_wire + 4 * j);
          CHECK(memcmp(&a->psd_amplitude[j], &x, sizeof x) == 0, v->name);
        }
      }
      break;
    }
    case PSDTRACE_COMMAND:
      CHECK(want->command.joint_count == got->command.joint_count, v->name);
      CHECK(want->command.led_enable_mask == got->command.led_enable_mask, v->name);
      CHECK(want->command.reference_sequence == got->command.reference_sequence, v->name);
      for (j = 0; j < want->command.joint_count; ++j) {
        CHECK(same_double(want->command.joint_velocity[j], got->command.joint_velocity[j]), v->name);
      }
      break;
    case PSDTRACE_STOP: CHECK(want->stop.reason == got->stop.reason, v->name); break;
    case PSDTRACE_HEARTBEAT: CHECK(want->heartbeat.sender_time_us == got->heartbeat.sender_time_us, v->name); break;
    case PSDTRACE_ERROR:
      CHECK(want->error.code == got->error.code, v->name);
      CHECK(same_bytes(want->error.text, want->error.text_length, got->error.text, got->error.text_length), v->name);
      break;
    default: CHECK(0, v->name);
  }
}

static int unpack(uint8_t type, const uint8_t *payload, size_t length, message *out) {
  switch (type) {
    case PSDTRACE_HELLO: return psdtrace_unpack_hello(payload, length, &out->hello);
    case PSDTRACE_INFO: return psdtrace_unpack_info(payload, length, &out->info);
    case PSDTRACE_TELEMETRY: return psdtrace_unpack_telemetry(payload, length, &out->telemetry);
    case PSDTRACE_COMMAND: return psdtrace_unpack_command(payload, length, &out->command);
    case PSDTRACE_STOP: return psdtrace_unpack_stop(payload, length, &out->stop);
    case PSDTRACE_HEARTBEAT: return psdtrace_unpack_heartbeat(payload, length, &out->heartbeat);
    case PSDTRACE_ERROR: return psdtrace_unpack_error(payload, length, &out->error);
    default: return -99;
  }
}

static uint32_t counter(const psdtrace_decoder_stats *s, const char *name) {
  if (!strcmp(name, "oversize")) return s->oversize;
  if (!strcmp(name, "cobs_errors")) return s->cobs_errors;
  if (!strcmp(name, "length_errors")) return s->length_errors;
  if (!strcmp(name, "crc_errors")) return s->crc_errors;
  if (!strcmp(name, "bad_versions")) return s->bad_versions;
  if (!strcmp(name, "unknown_types")) return s->unknown_types;
  return 0xFFFFFFFFu;
}

static uint8_t big[70000];

int main(void) {
  size_t i, k;
  static psdtrace_receiver rx;
  static uint8_t payload[70000];
  static uint8_t decoded[70000];
  const uint8_t check[] = "123456789";
  CHECK(psdtrace_crc32(check, 9) == 0xCBF43926u, "crc32 check value");
  for (i = 0; i < sizeof valid_vectors / sizeof valid_vectors[0]; ++i) {
    const valid_vector *v = &valid_vectors[i];
    message want, got;
    psdtrace_frame frame;
    long length;
    size_t encoded, wire_bytes;
    int frames = 0;
    v->build(&want);
    /* fields -> wire */
    encoded = psdtrace_encode_message(v->type, &want, v->sequence, big, sizeof big);
    CHECK(same_bytes(big, encoded, v->wire, v->wire_length), v->name);
    CHECK(encoded <= PSDTRACE_ENCODED_SIZE(psdtrace_pack_message(v->type, &want, payload, sizeof payload)), v->name);
    /* with exactly the room it needs, and one byte less */
    CHECK(psdtrace_encode_message(v->type, &want, v->sequence, big, v->wire_length) == v->wire_length, v->name);
    CHECK(psdtrace_encode_message(v->type, &want, v->sequence, big, v->wire_length - 1) == 0, v->name);
    /* payload -> the same bytes as the wire's, decoded by the plain COBS path */
    length = psdtrace_pack_message(v->type, &want, payload, sizeof payload);
    CHECK(length >= 0, v->name);
    {
      psdtrace_cobs_decoder d;
      size_t n = 0;
      uint8_t out[2];
      int m, j;
      psdtrace_cobs_decoder_reset(&d);
      for (k = 0; k + 1 < v->wire_length; ++k) {
        m = psdtrace_cobs_decode_byte(&d, v->wire[k], out);
        for (j = 0; j < m; ++j) decoded[n++] = out[j];
      }
      CHECK(psdtrace_cobs_decode_complete(&d), v->name);
      CHECK(n == (size_t)length + 12 && memcmp(decoded + 8, payload, (size_t)length) == 0, v->name);
      CHECK(psdtrace_cobs_encode(decoded, n, big, sizeof big) == v->wire_length - 1, v->name);
      CHECK(memcmp(big, v->wire, v->wire_length - 1) == 0, v->name);
    }
    /* wire -> fields, byte by byte, twice in a row (sequence repeat counted as a reset) */
    psdtrace_receiver_init(&rx);
    for (wire_bytes = 0; wire_bytes < 2; ++wire_bytes) {
      for (k = 0; k < v->wire_length; ++k) {
        if (psdtrace_receiver_push(&rx, v->wire[k], &frame)) {
          frames++;
          CHECK(k == v->wire_length - 1, v->name);
          CHECK(frame.message_type == v->type && frame.sequence == v->sequence, v->name);
          CHECK(frame.payload_length == (size_t)length, v->name);
          memset(&got, 0, sizeof got);
          if (length <= PSDTRACE_DEVICE_RX_PAYLOAD_MAX) {
            CHECK(frame.stored_length == (size_t)length, v->name);
            CHECK(unpack(v->type, frame.payload, frame.payload_length, &got) == PSDTRACE_OK, v->name);
          } else { /* accepted and counted, only the first bytes kept: unpack the packed payload */
            CHECK(frame.stored_length == PSDTRACE_DEVICE_RX_PAYLOAD_MAX, v->name);
            CHECK(memcmp(frame.payload, payload, PSDTRACE_DEVICE_RX_PAYLOAD_MAX) == 0, v->name);
            CHECK(unpack(v->type, payload, (size_t)length, &got) == PSDTRACE_OK, v->name);
          }
          check_fields(v, &want, &got);
        }
      }
    }
    CHECK(frames == 2 && rx.stats.frames == 2 && psdtrace_decoder_errors(&rx.stats) == 0, v->name);
    CHECK(rx.stats.sequence_resets == 1 && rx.stats.bytes == 2 * v->wire_length, v->name);
    /* every truncation of the payload is a layout error of the unpacker */
    for (k = 0; k < (size_t)length; ++k) CHECK(unpack(v->type, payload, k, &got) != PSDTRACE_OK, v->name);
  }
  for (i = 0; i < sizeof invalid_vectors / sizeof invalid_vectors[0]; ++i) {
    const invalid_vector *v = &invalid_vectors[i];
    psdtrace_frame frame;
    int frames = 0;
    psdtrace_receiver_init(&rx);
    for (k = 0; k < v->wire_length; ++k) frames += psdtrace_receiver_push(&rx, v->wire[k], &frame);
    CHECK(frames == 0 && rx.stats.frames == 0, v->name);
    CHECK(counter(&rx.stats, v->counter) == 1 && psdtrace_decoder_errors(&rx.stats) == 1, v->name);
    /* and a valid frame right after it is accepted: the receiver resynchronised */
    for (k = 0; k < valid_vectors[0].wire_length; ++k) frames += psdtrace_receiver_push(&rx, valid_vectors[0].wire[k], &frame);
    CHECK(frames == 1, v->name);
  }
  if (failures) {
    printf("%d check(s) failed\n", failures);
    return 1;
  }
  printf("golden vectors: %u valid, %u invalid: all match\n", (unsigned)(sizeof valid_vectors / sizeof valid_vectors[0]),
         (unsigned)(sizeof invalid_vectors / sizeof invalid_vectors[0]));
  return 0;
}
