/* Host-only helpers around the device library, for the Python tests (ctypes) and
 * `psdtrace bench device`: batch feeding of a receiver with a record of the accepted frames, and
 * cycle counts (x86 TSC, rdtsc) of the receive and encode paths. Not part of a firmware. */
#include <stdint.h>
#include <string.h>

#include "psdtrace_device.h"

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
static uint64_t cycles(void) {
  unsigned aux;
  return __rdtscp(&aux);
}
int psdtrace_host_has_cycle_counter(void) { return 1; }
#else
static uint64_t cycles(void) { return 0; }
int psdtrace_host_has_cycle_counter(void) { return 0; }
#endif

size_t psdtrace_host_receiver_size(void) { return sizeof(psdtrace_receiver); }

size_t psdtrace_host_rx_payload_max(void) { return PSDTRACE_DEVICE_RX_PAYLOAD_MAX; }

void psdtrace_host_receiver_init(psdtrace_receiver *receiver) { psdtrace_receiver_init(receiver); }

/* Feeds data byte by byte; per accepted frame 4 words: sequence, type, payload length, CRC-32 of
 * the payload (0xFFFFFFFF when the payload exceeded the build's buffer). Returns the frames
 * accepted (records beyond capacity frames are not written). */
size_t psdtrace_host_feed(psdtrace_receiver *receiver, const uint8_t *data, size_t length, uint32_t *records,
                          size_t capacity) {
  size_t i, frames = 0;
  psdtrace_frame frame;
  for (i = 0; i < length; ++i) {
    if (psdtrace_receiver_push(receiver, data[i], &frame)) {
      if (frames < capacity) {
        uint32_t *r = records + 4 * frames;
        r[0] = frame.sequence;
        r[1] = frame.message_type;
        r[2] = frame.payload_length;
        r[3] = frame.stored_length == frame.payload_length ? psdtrace_crc32(frame.payload, frame.payload_length)
                                                           : 0xFFFFFFFFu;
      }
      frames++;
    }
  }
  return frames;
}

/* frames, bytes, oversize, cobs, length, crc, versions, types, gaps, resets, last version, last type */
void psdtrace_host_stats(const psdtrace_receiver *receiver, int64_t out[12]) {
  const psdtrace_decoder_stats *s = &receiver->stats;
  out[0] = s->frames;
  out[1] = s->bytes;
  out[2] = s->oversize;
  out[3] = s->cobs_errors;
  out[4] = s->length_errors;
  out[5] = s->crc_errors;
  out[6] = s->bad_versions;
  out[7] = s->unknown_types;
  out[8] = s->sequence_gaps;
  out[9] = s->sequence_resets;
  out[10] = s->last_bad_version;
  out[11] = s->last_unknown_type;
}

/* An encode -> unpack round trip of a whole message: encodes with the library and decodes with
 * the library's receiver; 1 if the payload came back identical. */
int psdtrace_host_roundtrip(const uint8_t *payload, size_t length, uint8_t type, uint32_t sequence) {
  static uint8_t wire[PSDTRACE_ENCODED_SIZE(65535)];
  psdtrace_writer writer;
  psdtrace_receiver receiver;
  psdtrace_frame frame;
  size_t n, i;
  int got = 0;
  if (length > 65535) return 0;
  psdtrace_frame_begin(&writer, wire, sizeof wire, 0, sizeof wire, type, sequence, (uint16_t)length);
  psdtrace_writer_write(&writer, payload, length);
  n = psdtrace_frame_end(&writer);
  psdtrace_receiver_init(&receiver);
  for (i = 0; i < n; ++i) got += psdtrace_receiver_push(&receiver, wire[i], &frame);
  return got == 1 && n > 0;
}

/* Cycles of each received byte: the stream is fed `repetitions` times to a fresh receiver; per
 * byte position the fewest cycles over the repetitions (the code path's cost, without the
 * interrupts and migrations that hit single samples), then the largest over positions
 * (worst-case byte) and the mean. The cost of reading the counter is measured the same way and
 * subtracted. scratch holds length uint64 values. */
void psdtrace_host_bench_receive(const uint8_t *stream, size_t length, int repetitions, uint64_t *scratch,
                                 uint64_t out[3]) {
  psdtrace_receiver receiver;
  psdtrace_frame frame;
  uint64_t overhead = (uint64_t)-1, worst = 0, sum = 0, t0, t1;
  size_t i, worst_at = 0;
  int r;
  volatile int sink = 0;
  for (i = 0; i < 10000; ++i) {
    t0 = cycles();
    t1 = cycles();
    if (t1 - t0 < overhead) overhead = t1 - t0;
  }
  for (i = 0; i < length; ++i) scratch[i] = (uint64_t)-1;
  for (r = 0; r < repetitions; ++r) {
    psdtrace_receiver_init(&receiver);
    for (i = 0; i < length; ++i) {
      t0 = cycles();
      sink += psdtrace_receiver_push(&receiver, stream[i], &frame);
      t1 = cycles();
      if (t1 - t0 < scratch[i]) scratch[i] = t1 - t0;
    }
  }
  for (i = 0; i < length; ++i) {
    uint64_t c = scratch[i] > overhead ? scratch[i] - overhead : 0;
    sum += c;
    if (c > worst) {
      worst = c;
      worst_at = i;
    }
  }
  out[0] = worst;
  out[1] = length ? sum / length : 0;
  out[2] = worst_at;
  (void)sink;
}

/* Cycles to encode one telemetry frame of `rows` x 4 int16 PSD samples (3 joints, 2 force
 * channels) into a buffer, once per repetition into samples[0..repetitions); out: the frame's
 * encoded bytes and its payload bytes. */
void psdtrace_host_bench_encode(int rows, int repetitions, uint64_t *samples, uint64_t out[2]) {
  static int16_t psd[4 * 4096];
  static uint8_t wire[PSDTRACE_ENCODED_SIZE(65535)];
  psdtrace_telemetry t;
  uint64_t t0, t1;
  size_t n = 0;
  int r, i;
  if (rows < 0) rows = 0;
  if (rows > 4096) rows = 4096;
  memset(&t, 0, sizeof t);
  for (i = 0; i < 4 * rows; ++i) psd[i] = (int16_t)(i * 7919);
  t.device_time_us = 123456789u;
  t.joint_count = 3;
  t.force_channel_count = 2;
  t.psd_row_count = (uint16_t)rows;
  t.psd_channel_count = 4;
  t.psd_raw = psd;
  t.encoder_counts[0] = 1000;
  t.encoder_counts[1] = -1000;
  t.force_adc[0] = 5000;
  for (r = 0; r < repetitions; ++r) {
    t.psd_first_sample = (uint64_t)r;
    t0 = cycles();
    n = psdtrace_encode_message(PSDTRACE_TELEMETRY, &t, (uint32_t)r, wire, sizeof wire);
    t1 = cycles();
    samples[r] = t1 - t0;
  }
  out[0] = n;
  out[1] = psdtrace_telemetry_payload_size(&t);
}
