/* The board support the example firmware needs: what every psdtrace device has (encoders,
 * force-bridge ADC, PSD electrode ADC, motor drivers, LEDs, a UART or USB CDC). A real firmware
 * implements these on its MCU's HAL; board_host.c implements them on a PC for the test. */
#ifndef PSDTRACE_EXAMPLE_BOARD_H
#define PSDTRACE_EXAMPLE_BOARD_H

#include <stddef.h>
#include <stdint.h>

#define BOARD_JOINTS 3            /* linear x, pan, tilt (the paper's arm) */
#define BOARD_FORCE_CHANNELS 2
#define BOARD_PSD_CHANNELS 4
#define BOARD_PSD_ROWS 100        /* electrode samples per control period (100 kS/s at 1 kHz) */
#define BOARD_CONTROL_RATE 1000.0 /* [Hz] */

uint64_t board_time_us(void);
void board_read_encoders(int32_t counts[BOARD_JOINTS]);
void board_read_force(int32_t adc[BOARD_FORCE_CHANNELS]);
/* the DMA buffer of the period that just ended: BOARD_PSD_ROWS x BOARD_PSD_CHANNELS int16 */
const int16_t *board_psd_block(void);
void board_set_joint_velocity(int joint, double velocity); /* [rad/s] or [m/s] */
void board_set_leds(uint16_t mask);
/* starts sending n bytes (DMA or interrupt driven); the board calls firmware_uart_tx_done(n)
 * when they are out. Never called while a transfer is running. */
void board_uart_start_tx(const uint8_t *data, size_t n);

/* what the firmware offers the board's interrupts */
void firmware_init(void);
void firmware_uart_rx(const uint8_t *data, size_t n); /* UART RX interrupt / USB CDC receive callback */
void firmware_uart_tx_done(size_t n);                 /* UART TX complete interrupt */
void firmware_control_isr(void);                      /* timer interrupt at BOARD_CONTROL_RATE */

#endif
