/* The device session rules (docs/protocol.md, "Session") on the C library, with a host made of
 * the same library's encoder and receiver: hello -> info; telemetry once per period; commands
 * drive the set-points; watchdog after K periods; force hard limit, latched until hello; stop
 * confirmed, repeated stop confirmed again and nothing else; wrong joint count and foreign
 * versions answered with errors. J is taken at run time: the test runs with J = 2 and J = 3. */
#include <stdio.h>
#include <string.h>

#include "psdtrace_device.h"

static int failures = 0;
#define CHECK(condition)                                                              \
  do {                                                                                \
    if (!(condition)) {                                                               \
      printf("FAIL J=%d: %s (%s:%d)\n", current_joints, #condition, __FILE__, __LINE__); \
      failures++;                                                                     \
    }                                                                                 \
  } while (0)

static int current_joints = 0;
static psdtrace_device device;
static psdtrace_receiver host_rx;
static uint32_t host_sequence = 0;

typedef struct {
  int count;
  uint8_t types[64];
  uint32_t sequences[64];
  uint8_t stop_reason[64];
  uint8_t status[64];
  uint16_t error_code[64];
} received;

static void host_send(uint8_t type, const void *message) {
  uint8_t wire[512];
  size_t n = psdtrace_encode_message(type, message, host_sequence++, wire, sizeof wire);
  CHECK(n > 0);
  CHECK(psdtrace_device_rx_push(&device, wire, n) == n);
}

static void host_receive(received *out) {
  const uint8_t *data;
  size_t n, i;
  psdtrace_frame frame;
  memset(out, 0, sizeof *out);
  while ((n = psdtrace_device_tx_peek(&device, &data)) > 0) {
    for (i = 0; i < n; ++i) {
      if (psdtrace_receiver_push(&host_rx, data[i], &frame) && out->count < 64) {
        int k = out->count++;
        out->types[k] = frame.message_type;
        out->sequences[k] = frame.sequence;
        if (frame.message_type == PSDTRACE_STOP) out->stop_reason[k] = frame.payload[0];
        if (frame.message_type == PSDTRACE_TELEMETRY) {
          psdtrace_telemetry t;
          CHECK(psdtrace_unpack_telemetry(frame.payload, frame.payload_length, &t) == PSDTRACE_OK);
          CHECK(t.joint_count == current_joints && t.psd_row_count == 3 && t.encoder_counts[0] == 11);
          out->status[k] = t.status;
        }
        if (frame.message_type == PSDTRACE_ERROR) {
          psdtrace_error e;
          CHECK(psdtrace_unpack_error(frame.payload, frame.payload_length, &e) == PSDTRACE_OK);
          out->error_code[k] = e.code;
        }
      }
    }
    psdtrace_device_tx_consume(&device, n);
  }
}

static int32_t force_now = 0;

/* one control period: end the last with measurements, begin the next */
static void period(psdtrace_setpoints *sp) {
  static const int16_t psd[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  psdtrace_telemetry m;
  memset(&m, 0, sizeof m);
  m.joint_count = (uint8_t)current_joints;
  m.force_channel_count = 2;
  m.psd_row_count = 3;
  m.psd_channel_count = 4;
  m.psd_raw = psd;
  m.encoder_counts[0] = 11;
  m.force_adc[1] = force_now;
  psdtrace_device_step(&device, &m, sp);
}

static void command(double velocity, uint32_t reference) {
  psdtrace_command c;
  int j;
  memset(&c, 0, sizeof c);
  c.joint_count = (uint8_t)current_joints;
  c.reference_sequence = reference;
  c.led_enable_mask = 3;
  for (j = 0; j < current_joints; ++j) c.joint_velocity[j] = velocity * (j + 1);
  host_send(PSDTRACE_COMMAND, &c);
}

static int count_type(const received *r, uint8_t type) {
  int k, n = 0;
  for (k = 0; k < r->count; ++k) n += r->types[k] == type;
  return n;
}

static void run(int joints, uint16_t watchdog) {
  psdtrace_device_options options;
  psdtrace_setpoints sp;
  psdtrace_hello hello;
  psdtrace_stop stop;
  received r;
  uint32_t last_telemetry = 0;
  int k, j;
  current_joints = joints;
  memset(&options, 0, sizeof options);
  options.info.joint_count = (uint8_t)joints;
  options.info.force_channel_count = 2;
  options.info.psd_channel_count = 4;
  options.info.control_rate = 1000.0;
  for (j = 0; j < joints; ++j) options.info.encoder_counts_per_revolution[j] = 2000u;
  options.info.device_id = (const uint8_t *)"test";
  options.info.device_id_length = 4;
  options.watchdog_periods = watchdog;
  options.force_limit_enabled = 1;
  options.force_limit_adc = 1000;
  CHECK(psdtrace_device_init(&device, &options) == PSDTRACE_OK);
  psdtrace_receiver_init(&host_rx);

  /* before hello: no telemetry, no motion */
  for (k = 0; k < 3; ++k) period(&sp);
  host_receive(&r);
  CHECK(r.count == 0 && !sp.in_session && !sp.motors_enabled);

  /* hello -> info at the next period, telemetry from the period after */
  hello.host = (const uint8_t *)"host";
  hello.host_length = 4;
  host_send(PSDTRACE_HELLO, &hello);
  period(&sp);
  host_receive(&r);
  CHECK(r.count == 1 && r.types[0] == PSDTRACE_INFO);
  CHECK(sp.in_session && !sp.motors_enabled);
  CHECK(psdtrace_device_lockstep_ready(&device));
  period(&sp);
  host_receive(&r);
  CHECK(r.count == 1 && r.types[0] == PSDTRACE_TELEMETRY && r.status[0] == 0);
  last_telemetry = r.sequences[0];
  CHECK(!psdtrace_device_lockstep_ready(&device));

  /* commands answering each telemetry: motors on, the commanded rates, one telemetry a period */
  for (k = 0; k < 20; ++k) {
    command(0.5 + k, last_telemetry);
    CHECK(!psdtrace_device_lockstep_ready(&device)); /* queued, not handled until the period */
    psdtrace_device_poll(&device);
    CHECK(psdtrace_device_lockstep_ready(&device));
    period(&sp);
    CHECK(sp.motors_enabled && sp.led_enable_mask == 3);
    for (j = 0; j < joints; ++j) CHECK(sp.joint_velocity[j] == (0.5 + k) * (j + 1));
    host_receive(&r);
    /* the telemetry covers the period that just ended: motors on from the second answer */
    CHECK(r.count == 1 && r.types[0] == PSDTRACE_TELEMETRY);
    CHECK(k == 0 || (r.status[0] & PSDTRACE_STATUS_MOTORS_ENABLED));
    CHECK(r.sequences[0] == last_telemetry + 1);
    last_telemetry = r.sequences[0];
  }

  /* the host goes quiet: the motors run at most `watchdog` periods on the last command */
  for (k = 1; k <= watchdog + 3; ++k) {
    period(&sp);
    host_receive(&r);
    if (k < watchdog) {
      CHECK(sp.motors_enabled && count_type(&r, PSDTRACE_STOP) == 0);
    } else if (k == watchdog) {
      CHECK(!sp.motors_enabled && count_type(&r, PSDTRACE_STOP) == 1);
      CHECK(r.count == 2 && r.types[1] == PSDTRACE_STOP && r.stop_reason[1] == PSDTRACE_STOP_WATCHDOG);
    } else {
      CHECK(!sp.motors_enabled && count_type(&r, PSDTRACE_STOP) == 0);
    }
    CHECK(count_type(&r, PSDTRACE_TELEMETRY) == 1); /* telemetry goes on */
    for (j = 0; j < r.count; ++j) {
      if (r.types[j] == PSDTRACE_TELEMETRY && k > watchdog) {
        CHECK(r.status[j] == PSDTRACE_STATUS_WATCHDOG_STOPPED);
      }
    }
  }
  CHECK(device.counters.watchdog_stops == 1);
  /* a heartbeat re-arms without motion; the next command re-enables */
  command(2.0, 0);
  period(&sp);
  host_receive(&r);
  CHECK(sp.motors_enabled && sp.joint_velocity[0] == 2.0);

  /* a command for another joint count: error 8, set-points unchanged */
  {
    psdtrace_command c;
    memset(&c, 0, sizeof c);
    c.joint_count = (uint8_t)(joints < PSDTRACE_DEVICE_MAX_JOINTS ? joints + 1 : joints - 1);
    host_send(PSDTRACE_COMMAND, &c);
    period(&sp);
    host_receive(&r);
    CHECK(count_type(&r, PSDTRACE_ERROR) == 1 && device.counters.rejected_commands == 1);
    CHECK(sp.joint_velocity[0] == 2.0 || !sp.motors_enabled);
  }

  /* force hard limit: stop(2), status 0x04, latched: commands do not restart the motors */
  command(1.0, 0);
  period(&sp);
  force_now = -1001;
  command(1.0, 0);
  period(&sp); /* this period's end carries the force beyond the limit */
  host_receive(&r);
  CHECK(count_type(&r, PSDTRACE_STOP) == 1);
  for (k = 0; k < r.count; ++k) {
    if (r.types[k] == PSDTRACE_STOP) CHECK(r.stop_reason[k] == PSDTRACE_STOP_FORCE_LIMIT);
  }
  CHECK(r.types[r.count - 1] == PSDTRACE_TELEMETRY && (r.status[r.count - 1] & PSDTRACE_STATUS_FORCE_LIMIT_STOPPED));
  CHECK(!sp.motors_enabled);
  force_now = 0;
  for (k = 0; k < 5; ++k) {
    command(1.0, 0);
    period(&sp);
    CHECK(!sp.motors_enabled && sp.joint_velocity[0] == 0.0);
  }
  host_receive(&r);
  CHECK(count_type(&r, PSDTRACE_STOP) == 0);

  /* a new hello clears the latch */
  host_send(PSDTRACE_HELLO, &hello);
  command(1.5, 0);
  period(&sp);
  CHECK(sp.motors_enabled && sp.joint_velocity[0] == 1.5);
  host_receive(&r);

  /* host stop: confirmed with stop(0), no more telemetry, motors off */
  stop.reason = PSDTRACE_STOP_FINISHED;
  host_send(PSDTRACE_STOP, &stop);
  period(&sp);
  host_receive(&r);
  CHECK(r.count == 2 && r.types[0] == PSDTRACE_TELEMETRY && r.types[1] == PSDTRACE_STOP);
  CHECK(r.stop_reason[1] == PSDTRACE_STOP_HOST_REQUEST && !sp.in_session && !sp.motors_enabled);
  for (k = 0; k < 3; ++k) period(&sp);
  host_receive(&r);
  CHECK(r.count == 0);
  /* repeated stops: confirmed again, nothing else happens */
  host_send(PSDTRACE_STOP, &stop);
  host_send(PSDTRACE_STOP, &stop);
  period(&sp);
  host_receive(&r);
  CHECK(r.count == 2 && r.types[0] == PSDTRACE_STOP && r.types[1] == PSDTRACE_STOP);
  CHECK(!sp.in_session && !sp.motors_enabled);
  command(1.0, 0); /* a command outside a session moves nothing */
  period(&sp);
  period(&sp);
  host_receive(&r);
  CHECK(r.count == 0 && !sp.motors_enabled);

  /* another protocol version: answered with error 1 */
  {
    uint8_t wire[64];
    psdtrace_heartbeat h;
    size_t n;
    h.sender_time_us = 5;
    n = psdtrace_encode_message(PSDTRACE_HEARTBEAT, &h, 7, wire, sizeof wire);
    /* rewrite version 1 -> 2 and fix the CRC: decode, patch, re-encode */
    {
      uint8_t raw[32];
      psdtrace_cobs_decoder d;
      uint8_t out[2];
      size_t m = 0, i;
      int c, q;
      uint32_t crc;
      psdtrace_cobs_decoder_reset(&d);
      for (i = 0; i + 1 < n; ++i) {
        c = psdtrace_cobs_decode_byte(&d, wire[i], out);
        for (q = 0; q < c; ++q) raw[m++] = out[q];
      }
      raw[0] = 2;
      crc = psdtrace_crc32(raw, m - 4);
      for (i = 0; i < 4; ++i) raw[m - 4 + i] = (uint8_t)(crc >> (8 * i));
      n = psdtrace_cobs_encode(raw, m, wire, sizeof wire);
      wire[n++] = 0;
    }
    CHECK(psdtrace_device_rx_push(&device, wire, n) == n);
    period(&sp);
    host_receive(&r);
    CHECK(r.count == 1 && r.types[0] == PSDTRACE_ERROR && r.error_code[0] == PSDTRACE_ERROR_BAD_VERSION);
    CHECK(device.receiver.stats.bad_versions == 1);
  }
  /* the host's receiver saw every device frame in order */
  CHECK(host_rx.stats.sequence_gaps == 0 && host_rx.stats.sequence_resets == 0 && psdtrace_decoder_errors(&host_rx.stats) == 0);
}

int main(void) {
  psdtrace_device_options bad;
  memset(&bad, 0, sizeof bad);
  bad.info.joint_count = 0;
  bad.watchdog_periods = 2;
  CHECK(psdtrace_device_init(&device, &bad) != PSDTRACE_OK);
  bad.info.joint_count = PSDTRACE_DEVICE_MAX_JOINTS + 1;
  CHECK(psdtrace_device_init(&device, &bad) != PSDTRACE_OK);
  bad.info.joint_count = 2;
  bad.watchdog_periods = 0;
  CHECK(psdtrace_device_init(&device, &bad) != PSDTRACE_OK);
  run(2, 2);
  run(3, 2);
  run(3, 5);
  run(1, 1);
  if (failures) {
    printf("%d check(s) failed\n", failures);
    return 1;
  }
  printf("session rules: J = 1, 2, 3; watchdog 1, 2, 5 periods: all pass\n");
  return 0;
}
