/* The example firmware on a PC: a simulated board (motors integrate the commanded rates into
 * the encoders) and a scripted host built from the same library, exchanging bytes through two
 * queues as a UART would. The host: hello -> info; 50 telemetry frames answered with commands;
 * silence -> the device's watchdog stop within 2 periods; stop -> confirmed, telemetry ends.
 * Exit status 0 when the firmware behaved so. */
#include <stdio.h>
#include <string.h>

#include "board.h"
#include "psdtrace_device.h"

static uint64_t now_us = 0;
static double joint_position[BOARD_JOINTS];
static double joint_velocity[BOARD_JOINTS];
static int16_t psd_block[BOARD_PSD_ROWS * BOARD_PSD_CHANNELS];
static uint8_t to_host[1 << 16];
static size_t to_host_length = 0;

uint64_t board_time_us(void) { return now_us; }
void board_read_encoders(int32_t counts[BOARD_JOINTS]) {
  int j;
  for (j = 0; j < BOARD_JOINTS; ++j) counts[j] = (int32_t)(joint_position[j] * 2000.0 / 6.283185307179586);
}
void board_read_force(int32_t adc[BOARD_FORCE_CHANNELS]) {
  adc[0] = 1000;
  adc[1] = -1000;
}
const int16_t *board_psd_block(void) { return psd_block; }
void board_set_joint_velocity(int joint, double velocity) { joint_velocity[joint] = velocity; }
void board_set_leds(uint16_t mask) { (void)mask; }
void board_uart_start_tx(const uint8_t *data, size_t n) { /* "DMA": copied out at once */
  if (to_host_length + n <= sizeof to_host) {
    memcpy(to_host + to_host_length, data, n);
    to_host_length += n;
  }
  firmware_uart_tx_done(n);
}

/* the host's side */
static psdtrace_receiver host;
static uint32_t host_sequence = 0;
static int telemetry_seen = 0, info_seen = 0, watchdog_stops = 0, confirmations = 0;
static uint32_t last_telemetry_sequence = 0;
static uint8_t last_status = 0;

static void host_send(uint8_t type, const void *message) {
  uint8_t wire[256];
  size_t n = psdtrace_encode_message(type, message, host_sequence++, wire, sizeof wire);
  firmware_uart_rx(wire, n);
}

static void host_read(void) {
  size_t i;
  psdtrace_frame frame;
  for (i = 0; i < to_host_length; ++i) {
    if (!psdtrace_receiver_push(&host, to_host[i], &frame)) continue;
    if (frame.message_type == PSDTRACE_INFO) info_seen++;
    if (frame.message_type == PSDTRACE_TELEMETRY) {
      telemetry_seen++;
      last_telemetry_sequence = frame.sequence;
      last_status = frame.payload[22];
    }
    if (frame.message_type == PSDTRACE_STOP && frame.payload[0] == PSDTRACE_STOP_WATCHDOG) watchdog_stops++;
    if (frame.message_type == PSDTRACE_STOP && frame.payload[0] == PSDTRACE_STOP_HOST_REQUEST) confirmations++;
  }
  to_host_length = 0;
}

static void period(void) {
  int j;
  now_us += 1000;
  for (j = 0; j < BOARD_JOINTS; ++j) joint_position[j] += joint_velocity[j] * 1e-3;
  firmware_control_isr();
  host_read();
}

int main(void) {
  psdtrace_hello hello;
  psdtrace_command command;
  psdtrace_stop stop;
  int k, ok = 1, telemetry_before;
  firmware_init();
  psdtrace_receiver_init(&host);
  hello.host = (const uint8_t *)"example host";
  hello.host_length = 12;
  host_send(PSDTRACE_HELLO, &hello);
  period();
  period();
  ok &= info_seen == 1 && telemetry_seen == 1;
  memset(&command, 0, sizeof command);
  command.joint_count = BOARD_JOINTS;
  command.led_enable_mask = 1;
  for (k = 0; k < 50; ++k) {
    command.reference_sequence = last_telemetry_sequence;
    command.joint_velocity[1] = 0.5;
    host_send(PSDTRACE_COMMAND, &command);
    period();
  }
  ok &= telemetry_seen == 51 && (last_status & PSDTRACE_STATUS_MOTORS_ENABLED) && joint_position[1] > 0.02;
  for (k = 0; k < 4; ++k) period(); /* the host goes quiet */
  ok &= watchdog_stops == 1 && (last_status & PSDTRACE_STATUS_WATCHDOG_STOPPED) && joint_velocity[1] == 0.0;
  stop.reason = PSDTRACE_STOP_FINISHED;
  host_send(PSDTRACE_STOP, &stop);
  period();
  telemetry_before = telemetry_seen;
  for (k = 0; k < 5; ++k) period();
  ok &= confirmations == 1 && telemetry_seen == telemetry_before;
  ok &= psdtrace_decoder_errors(&host.stats) == 0 && host.stats.sequence_gaps == 0;
  printf("example firmware: info %d, telemetry %d, watchdog stops %d, stop confirmations %d: %s\n", info_seen,
         telemetry_seen, watchdog_stops, confirmations, ok ? "as the host expects" : "FAILED");
  return ok ? 0 : 1;
}
