/* An example psdtrace firmware: the whole protocol side is psdtrace_device (docs/firmware.md).
 * Interrupts: the UART receive callback queues bytes; the control timer interrupt ends the
 * period that just elapsed (measurements -> telemetry, force limit) and begins the next
 * (received frames, watchdog -> set-points); the UART transmit-complete interrupt sends more. */
#include <string.h>

#include "board.h"
#include "psdtrace_device.h"

static psdtrace_device device;     /* the only state: one context, statically allocated */
static volatile int tx_busy = 0;   /* a UART transfer is running */

/* Called from the control interrupt and from the UART's transmit-complete interrupt: on a real
 * MCU mask the UART interrupt around it (or run both at one priority) so tx_busy is not raced. */
static void start_tx_if_idle(void) {
  const uint8_t *data;
  size_t n;
  if (tx_busy) return;
  n = psdtrace_device_tx_peek(&device, &data);
  if (n == 0) return;
  if (n > 256) n = 256; /* any chunk size the UART/DMA likes */
  tx_busy = 1;
  board_uart_start_tx(data, n);
}

void firmware_init(void) {
  psdtrace_device_options options;
  static const char device_id[] = "example-arm-01";
  static const char firmware_version[] = "example 1.0";
  int j;
  memset(&options, 0, sizeof options);
  options.info.joint_count = BOARD_JOINTS;
  options.info.force_channel_count = BOARD_FORCE_CHANNELS;
  options.info.psd_channel_count = BOARD_PSD_CHANNELS;
  options.info.led_slot_count = 1;
  options.info.psd_format = PSDTRACE_PSD_RAW_INT16;
  options.info.psd_adc_bits = 16;
  options.info.force_adc_bits = 24;
  options.info.psd_samples_per_telemetry = BOARD_PSD_ROWS;
  options.info.psd_samples_per_slot = 0;
  options.info.control_rate = BOARD_CONTROL_RATE;
  options.info.psd_sample_rate = BOARD_CONTROL_RATE * BOARD_PSD_ROWS;
  options.info.led_modulation_frequency = 10000.0;
  for (j = 0; j < BOARD_JOINTS; ++j) options.info.encoder_counts_per_revolution[j] = 2000u;
  options.info.device_id = (const uint8_t *)device_id;
  options.info.device_id_length = (uint8_t)(sizeof device_id - 1);
  options.info.firmware_version = (const uint8_t *)firmware_version;
  options.info.firmware_version_length = (uint8_t)(sizeof firmware_version - 1);
  options.watchdog_periods = 2;
  options.force_limit_enabled = 1;
  options.force_limit_adc = 7549746; /* 90 % of a 24-bit bridge ADC's range */
  psdtrace_device_init(&device, &options);
}

void firmware_uart_rx(const uint8_t *data, size_t n) { psdtrace_device_rx_push(&device, data, n); }

void firmware_uart_tx_done(size_t n) {
  psdtrace_device_tx_consume(&device, n);
  tx_busy = 0;
  start_tx_if_idle();
}

void firmware_control_isr(void) {
  static uint64_t psd_first_sample = 0;
  psdtrace_telemetry measured;
  psdtrace_setpoints setpoints;
  int j;
  /* 1. the period that just ended: what the sensors measured */
  memset(&measured, 0, sizeof measured);
  measured.device_time_us = board_time_us();
  measured.psd_first_sample = psd_first_sample;
  measured.joint_count = BOARD_JOINTS;
  measured.force_channel_count = BOARD_FORCE_CHANNELS;
  measured.psd_format = PSDTRACE_PSD_RAW_INT16;
  measured.psd_row_count = BOARD_PSD_ROWS;
  measured.psd_channel_count = BOARD_PSD_CHANNELS;
  measured.psd_raw = board_psd_block();
  board_read_encoders(measured.encoder_counts);
  board_read_force(measured.force_adc);
  psd_first_sample += BOARD_PSD_ROWS;
  if (psdtrace_device_end_period(&device, &measured)) { /* force hard limit: stop at once */
    for (j = 0; j < BOARD_JOINTS; ++j) board_set_joint_velocity(j, 0.0);
  }
  /* 2. the period that starts: the host's last command, or zeros (watchdog, stop, no session) */
  psdtrace_device_begin_period(&device, &setpoints);
  for (j = 0; j < BOARD_JOINTS; ++j) board_set_joint_velocity(j, setpoints.joint_velocity[j]);
  board_set_leds(setpoints.in_session ? setpoints.led_enable_mask : 0);
  /* 3. what the session queued (info, telemetry, stop, error) goes out */
  start_tx_if_idle();
}
