/*
 * psdtrace_device -- the device side of the psdtrace wire protocol, version 1, for firmware.
 *
 * C99, no heap, no libc beyond <stdint.h>, <stddef.h> and <string.h>, no global state: every
 * object is a struct the caller owns, every buffer is sized by a macro below (define it before
 * including this header, and identically for psdtrace_device.c, e.g. with -D on the compiler's
 * command line). The protocol itself is specified byte by byte in docs/protocol.md; how to put
 * this library into a firmware is docs/firmware.md.
 *
 * Layers, each usable alone:
 *   - CRC-32 (IEEE / zip)                          psdtrace_crc32*
 *   - COBS encoder, streaming COBS decoder         psdtrace_cobs_*
 *   - frame writer: header + payload + CRC, COBS  psdtrace_writer_*, psdtrace_frame_*
 *   - pack / unpack of every version-1 message     psdtrace_pack_*, psdtrace_encode_*, psdtrace_unpack_*
 *   - receiver fed byte by byte, counting every    psdtrace_receiver_*
 *     kind of corruption as the host's FrameDecoder (python/psdtrace/hardware/protocol.py) does
 *   - the device's session rules                   psdtrace_device_*
 *
 * Floats travel as IEEE-754 little-endian; the library assumes the target's float and double
 * are IEEE-754 binary32 / binary64 (true of every MCU with an FPU and of soft-float ABIs).
 */
#ifndef PSDTRACE_DEVICE_H
#define PSDTRACE_DEVICE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------------------------------------
 * compile-time sizes */

/** Joints the device can drive (J on the wire is taken at run time, 1..this). */
#ifndef PSDTRACE_DEVICE_MAX_JOINTS
#define PSDTRACE_DEVICE_MAX_JOINTS 8
#endif
/** Force-sensor ADC channels (F on the wire, 0..this). */
#ifndef PSDTRACE_DEVICE_MAX_FORCE_CHANNELS
#define PSDTRACE_DEVICE_MAX_FORCE_CHANNELS 8
#endif
/** Payload bytes of a received frame that the receiver keeps (>= 64). A valid frame with a
 * longer payload is still accepted and counted (as the host does) but arrives with
 * stored_length < payload_length; a command of J joints needs 8 + 8 J, a hello 1 + 255. */
#ifndef PSDTRACE_DEVICE_RX_PAYLOAD_MAX
#define PSDTRACE_DEVICE_RX_PAYLOAD_MAX 320
#endif
/** Encoded bytes without a 0x00 after which a run is counted as oversize and dropped. The
 * host's FrameDecoder uses 65806 (the longest possible frame); keep it so to count alike. */
#ifndef PSDTRACE_DEVICE_MAX_ENCODED_FRAME
#define PSDTRACE_DEVICE_MAX_ENCODED_FRAME 65806u
#endif
/** Bytes between the UART/USB receive callback and the control interrupt (ring). */
#ifndef PSDTRACE_DEVICE_RX_RING
#define PSDTRACE_DEVICE_RX_RING 512
#endif
/** Encoded bytes queued for the UART/USB transmitter (ring). Must hold at least one whole
 * encoded telemetry frame (psdtrace_encoded_size(psdtrace_telemetry_payload_size(...)) bytes)
 * plus an info and a stop; telemetry that does not fit is dropped whole and counted. */
#ifndef PSDTRACE_DEVICE_TX_RING
#define PSDTRACE_DEVICE_TX_RING 4096
#endif
/** 1: CRC-32 by a 1 KiB const table (fast); 0: bitwise (no table, ~8x slower). */
#ifndef PSDTRACE_DEVICE_CRC_TABLE
#define PSDTRACE_DEVICE_CRC_TABLE 1
#endif

/* ---------------------------------------------------------------------------------------------
 * protocol constants (docs/protocol.md) */

#define PSDTRACE_PROTOCOL_VERSION 1
#define PSDTRACE_HEADER_SIZE 8
#define PSDTRACE_CRC_SIZE 4
#define PSDTRACE_MAX_PAYLOAD 65535u
/** Encoded size (with the 0x00 delimiter) of a frame whose payload has n bytes. */
#define PSDTRACE_ENCODED_SIZE(n) \
  ((size_t)(n) + 12u + ((size_t)(n) + 12u) / 254u + 1u + 1u)

enum psdtrace_message_type {
  PSDTRACE_HELLO = 0x01,
  PSDTRACE_INFO = 0x02,
  PSDTRACE_TELEMETRY = 0x03,
  PSDTRACE_COMMAND = 0x04,
  PSDTRACE_STOP = 0x05,
  PSDTRACE_HEARTBEAT = 0x06,
  PSDTRACE_ERROR = 0x07
};

enum psdtrace_psd_format { PSDTRACE_PSD_RAW_INT16 = 0, PSDTRACE_PSD_AMPLITUDE_FLOAT32 = 1 };

enum psdtrace_stop_reason {
  PSDTRACE_STOP_HOST_REQUEST = 0,
  PSDTRACE_STOP_USER_INTERRUPT = 1,
  PSDTRACE_STOP_FORCE_LIMIT = 2,
  PSDTRACE_STOP_LINK_LOST = 3,
  PSDTRACE_STOP_WATCHDOG = 4,
  PSDTRACE_STOP_FINISHED = 5,
  PSDTRACE_STOP_DEVICE_FAULT = 6
};

enum psdtrace_error_code {
  PSDTRACE_ERROR_BAD_VERSION = 1,
  PSDTRACE_ERROR_UNKNOWN_TYPE = 2,
  PSDTRACE_ERROR_BAD_LENGTH = 3,
  PSDTRACE_ERROR_BAD_CRC = 4,
  PSDTRACE_ERROR_NOT_READY = 5,
  PSDTRACE_ERROR_WATCHDOG = 6,
  PSDTRACE_ERROR_FORCE_LIMIT = 7,
  PSDTRACE_ERROR_BAD_COMMAND = 8,
  PSDTRACE_ERROR_INTERNAL = 9
};

/** Telemetry status bits. */
enum psdtrace_status {
  PSDTRACE_STATUS_MOTORS_ENABLED = 0x01,
  PSDTRACE_STATUS_WATCHDOG_STOPPED = 0x02,
  PSDTRACE_STATUS_FORCE_LIMIT_STOPPED = 0x04,
  PSDTRACE_STATUS_HOST_STOPPED = 0x08
};

/** Results of the pack/unpack/encode calls. */
enum psdtrace_result {
  PSDTRACE_OK = 0,
  PSDTRACE_E_LENGTH = -1,    /**< payload does not match its type's layout */
  PSDTRACE_E_CAPACITY = -2,  /**< a count beyond a PSDTRACE_DEVICE_MAX_* macro, or no room */
  PSDTRACE_E_ARGUMENT = -3   /**< a field out of its wire range (e.g. a text over 255 bytes) */
};

/* ---------------------------------------------------------------------------------------------
 * CRC-32 (polynomial 0x04C11DB7 reflected, init 0xFFFFFFFF, final xor 0xFFFFFFFF) */

#define PSDTRACE_CRC32_INIT 0xFFFFFFFFu
/** Running register: start with PSDTRACE_CRC32_INIT, the CRC is the final value ^ 0xFFFFFFFF. */
uint32_t psdtrace_crc32_update(uint32_t crc, const uint8_t *data, size_t length);
uint32_t psdtrace_crc32_update_byte(uint32_t crc, uint8_t byte);
/** CRC-32 of a buffer (zlib.crc32). */
uint32_t psdtrace_crc32(const uint8_t *data, size_t length);

/* ---------------------------------------------------------------------------------------------
 * COBS */

/** COBS-encodes length bytes (no delimiter appended). Returns the encoded length, or 0 when
 * capacity (at least length + length / 254 + 1) is too small. */
size_t psdtrace_cobs_encode(const uint8_t *data, size_t length, uint8_t *out, size_t capacity);

/** Streaming COBS decoder of one chunk (the bytes between two 0x00). */
typedef struct {
  uint8_t remaining;  /**< data bytes left in the current block */
  uint8_t code;       /**< code byte of the current block (0 before the first) */
} psdtrace_cobs_decoder;

void psdtrace_cobs_decoder_reset(psdtrace_cobs_decoder *decoder);
/** Feeds one non-zero encoded byte; writes 0, 1 or 2 decoded bytes to out, returns how many. */
int psdtrace_cobs_decode_byte(psdtrace_cobs_decoder *decoder, uint8_t byte, uint8_t out[2]);
/** At the chunk's end: 1 if the chunk was valid COBS (the last block complete), else 0. */
int psdtrace_cobs_decode_complete(const psdtrace_cobs_decoder *decoder);

/* ---------------------------------------------------------------------------------------------
 * frame writer: payload bytes into a plain buffer, or a whole frame (header, payload, CRC,
 * COBS, 0x00) into a linear or ring buffer, one pass, no intermediate copy */

typedef struct {
  uint8_t *buffer;      /**< linear buffer, or the ring's storage */
  size_t capacity;      /**< bytes of buffer (ring size) */
  size_t start;         /**< index of the first byte written (ring: the producer index) */
  size_t limit;         /**< at most this many bytes may be written */
  size_t length;        /**< bytes written so far */
  size_t code_at;       /**< COBS: offset of the open block's code byte */
  uint32_t crc;         /**< CRC register over header and payload */
  uint8_t code;         /**< COBS: 1 + data bytes in the open block */
  uint8_t block_open;   /**< COBS: a block is open (not after a 0xFF block) */
  uint8_t framed;       /**< 1: COBS frame; 0: plain payload bytes */
  uint8_t overflow;     /**< a byte did not fit: the result is unusable */
  uint32_t payload_expected;  /**< framed: the payload length announced in the header */
  uint32_t payload_written;   /**< framed: payload bytes written so far */
} psdtrace_writer;

/** A writer of plain payload bytes into out[0..capacity). */
void psdtrace_writer_init_payload(psdtrace_writer *writer, uint8_t *out, size_t capacity);
/** Starts a frame into out[start ..] (a ring of capacity bytes; start = 0 for a linear
 * buffer), at most limit bytes: writes the header through CRC and COBS. */
void psdtrace_frame_begin(psdtrace_writer *writer, uint8_t *out, size_t capacity, size_t start, size_t limit,
                          uint8_t message_type, uint32_t sequence, uint16_t payload_length);
void psdtrace_writer_put(psdtrace_writer *writer, uint8_t byte);
void psdtrace_writer_write(psdtrace_writer *writer, const uint8_t *data, size_t length);
/** Ends the frame (CRC, last code byte, 0x00). Returns the frame's encoded length with the
 * delimiter, or 0 on overflow or when the payload written differs from the one announced. */
size_t psdtrace_frame_end(psdtrace_writer *writer);

/* ---------------------------------------------------------------------------------------------
 * messages (field meanings and units: docs/protocol.md) */

typedef struct {
  const uint8_t *host;  /**< UTF-8, not terminated */
  uint8_t host_length;
} psdtrace_hello;

typedef struct {
  uint8_t joint_count;                  /**< J, 1..PSDTRACE_DEVICE_MAX_JOINTS */
  uint8_t force_channel_count;
  uint8_t psd_channel_count;            /**< electrodes (4) */
  uint8_t led_slot_count;
  uint8_t psd_format;                   /**< enum psdtrace_psd_format */
  uint8_t psd_adc_bits;
  uint8_t force_adc_bits;
  uint16_t psd_samples_per_telemetry;   /**< nominal rows per telemetry frame */
  uint32_t psd_samples_per_slot;        /**< raw samples per LED slot, 0: one LED always lit */
  double control_rate;                  /**< [Hz] */
  double psd_sample_rate;               /**< [Hz] */
  double led_modulation_frequency;      /**< [Hz], 0: unmodulated */
  uint32_t encoder_counts_per_revolution[PSDTRACE_DEVICE_MAX_JOINTS];
  const uint8_t *device_id;             /**< UTF-8, not terminated */
  uint8_t device_id_length;
  const uint8_t *firmware_version;      /**< UTF-8, not terminated */
  uint8_t firmware_version_length;
} psdtrace_info;

typedef struct {
  uint64_t device_time_us;     /**< [us] device clock at the end of the period */
  uint64_t psd_first_sample;   /**< raw sample (raw format) or LED slot (amplitudes) index of row 0 */
  uint8_t joint_count;         /**< J */
  uint8_t force_channel_count; /**< F */
  uint8_t psd_format;          /**< enum psdtrace_psd_format */
  uint8_t led_slot;            /**< LED lit for row 0 */
  uint16_t psd_row_count;      /**< N */
  uint8_t status;              /**< enum psdtrace_status bits (the session overwrites them) */
  uint8_t psd_channel_count;   /**< C */
  int32_t encoder_counts[PSDTRACE_DEVICE_MAX_JOINTS];
  int32_t force_adc[PSDTRACE_DEVICE_MAX_FORCE_CHANNELS];
  /** Pack: N x C row-major samples in native order, psd_raw (int16 format) or psd_amplitude
   * (float32 format). Unpack: both NULL; psd_wire points at the N x C little-endian values
   * inside the payload (read them with psdtrace_read_i16le / psdtrace_read_f32le). */
  const int16_t *psd_raw;
  const float *psd_amplitude;
  const uint8_t *psd_wire;
} psdtrace_telemetry;

typedef struct {
  uint32_t reference_sequence;  /**< sequence of the telemetry this command answers */
  uint8_t joint_count;          /**< J */
  uint16_t led_enable_mask;     /**< bit k lights LED slot k */
  double joint_velocity[PSDTRACE_DEVICE_MAX_JOINTS];  /**< [rad/s] or [m/s] */
} psdtrace_command;

typedef struct {
  uint8_t reason;  /**< enum psdtrace_stop_reason (unknown values kept) */
} psdtrace_stop;

typedef struct {
  uint64_t sender_time_us;
} psdtrace_heartbeat;

typedef struct {
  uint16_t code;        /**< enum psdtrace_error_code or device-specific */
  const uint8_t *text;  /**< UTF-8, not terminated */
  uint16_t text_length;
} psdtrace_error;

/* Payload sizes (bytes). */
size_t psdtrace_hello_payload_size(const psdtrace_hello *message);
size_t psdtrace_info_payload_size(const psdtrace_info *message);
size_t psdtrace_telemetry_payload_size(const psdtrace_telemetry *message);
size_t psdtrace_command_payload_size(const psdtrace_command *message);
#define PSDTRACE_STOP_PAYLOAD_SIZE 4u
#define PSDTRACE_HEARTBEAT_PAYLOAD_SIZE 8u
size_t psdtrace_error_payload_size(const psdtrace_error *message);

/* Payload bytes into a writer (plain or framed). PSDTRACE_OK, or an error when a field is out
 * of range (nothing useful was written then). */
int psdtrace_write_hello(psdtrace_writer *writer, const psdtrace_hello *message);
int psdtrace_write_info(psdtrace_writer *writer, const psdtrace_info *message);
int psdtrace_write_telemetry(psdtrace_writer *writer, const psdtrace_telemetry *message);
int psdtrace_write_command(psdtrace_writer *writer, const psdtrace_command *message);
int psdtrace_write_stop(psdtrace_writer *writer, const psdtrace_stop *message);
int psdtrace_write_heartbeat(psdtrace_writer *writer, const psdtrace_heartbeat *message);
int psdtrace_write_error(psdtrace_writer *writer, const psdtrace_error *message);

/** A whole frame (COBS, 0x00) of one message into out[0..capacity). Returns the encoded length
 * with the delimiter, or 0 (a field out of range, or no room: see PSDTRACE_ENCODED_SIZE). */
size_t psdtrace_encode_message(uint8_t message_type, const void *message, uint32_t sequence, uint8_t *out,
                               size_t capacity);
/** The payload of one message into out[0..capacity); its length, or a negative psdtrace_result. */
long psdtrace_pack_message(uint8_t message_type, const void *message, uint8_t *out, size_t capacity);

/* Unpack a payload (exactly payload_length bytes). Pointers in the result point into payload.
 * PSDTRACE_OK, PSDTRACE_E_LENGTH (not the type's layout: the host counts it a length error) or
 * PSDTRACE_E_CAPACITY (valid, but J or F beyond this build's macros). */
int psdtrace_unpack_hello(const uint8_t *payload, size_t length, psdtrace_hello *out);
int psdtrace_unpack_info(const uint8_t *payload, size_t length, psdtrace_info *out);
int psdtrace_unpack_telemetry(const uint8_t *payload, size_t length, psdtrace_telemetry *out);
int psdtrace_unpack_command(const uint8_t *payload, size_t length, psdtrace_command *out);
int psdtrace_unpack_stop(const uint8_t *payload, size_t length, psdtrace_stop *out);
int psdtrace_unpack_heartbeat(const uint8_t *payload, size_t length, psdtrace_heartbeat *out);
int psdtrace_unpack_error(const uint8_t *payload, size_t length, psdtrace_error *out);

int16_t psdtrace_read_i16le(const uint8_t *bytes);
float psdtrace_read_f32le(const uint8_t *bytes);

/* ---------------------------------------------------------------------------------------------
 * receiver: fed byte by byte; counts as FrameDecoder (DecoderStats) does. Every rejected chunk
 * between two 0x00 is counted once, under the first check it fails: oversize, COBS, length
 * (< 12 bytes or payload_length wrong), CRC, version, type, layout (length). */

typedef struct {
  uint32_t frames;          /**< valid frames delivered */
  uint32_t bytes;           /**< bytes fed (modulo 2^32, as every counter here) */
  uint32_t oversize;
  uint32_t cobs_errors;
  uint32_t length_errors;
  uint32_t crc_errors;
  uint32_t bad_versions;
  uint32_t unknown_types;
  uint32_t sequence_gaps;
  uint32_t sequence_resets;
  int16_t last_bad_version;   /**< -1: none seen */
  int16_t last_unknown_type;  /**< -1: none seen */
} psdtrace_decoder_stats;

/** One valid received frame. payload points into the receiver and stays valid until the next
 * byte is pushed. stored_length < payload_length when the payload exceeded
 * PSDTRACE_DEVICE_RX_PAYLOAD_MAX (then only its first bytes are there). */
typedef struct {
  uint8_t message_type;
  uint32_t sequence;
  const uint8_t *payload;
  uint16_t payload_length;
  uint16_t stored_length;
} psdtrace_frame;

typedef struct {
  psdtrace_decoder_stats stats;
  psdtrace_cobs_decoder cobs;
  uint32_t encoded_length;   /* bytes of the current chunk */
  uint32_t decoded_length;   /* bytes out of COBS */
  uint32_t crc;
  uint32_t info_text1_at, info_text2_at, info_end;  /* info layout, tracked as it streams */
  uint32_t last_sequence;
  uint8_t has_last_sequence;
  uint8_t discarding;        /* inside an oversize run */
  uint8_t tail[4];           /* the last 4 decoded bytes (the CRC at the end) */
  uint8_t header[PSDTRACE_HEADER_SIZE];
  uint8_t payload[PSDTRACE_DEVICE_RX_PAYLOAD_MAX];
} psdtrace_receiver;

void psdtrace_receiver_init(psdtrace_receiver *receiver);
/** Forget the last sequence number (the next frame starts a new count). */
void psdtrace_receiver_reset_sequence(psdtrace_receiver *receiver);
/** Feeds one byte. Returns 1 and fills *frame when it completed a valid frame, else 0. */
int psdtrace_receiver_push(psdtrace_receiver *receiver, uint8_t byte, psdtrace_frame *frame);
/** Bytes received after the last 0x00 (a frame in progress), as FrameDecoder.pending_bytes. */
uint32_t psdtrace_receiver_pending_bytes(const psdtrace_receiver *receiver);
/** Sum of the rejected-chunk counters (DecoderStats.errors). */
uint32_t psdtrace_decoder_errors(const psdtrace_decoder_stats *stats);

/* ---------------------------------------------------------------------------------------------
 * the device session (docs/protocol.md, "Session"; docs/firmware.md)
 *
 *   UART/USB receive callback:  psdtrace_device_rx_push(device, bytes, n)
 *   control interrupt, once per period:
 *       psdtrace_device_end_period(device, &measured)   the period that just ended
 *       psdtrace_device_begin_period(device, &setpoints) the period that starts: apply setpoints
 *     (or psdtrace_device_step(device, &measured, &setpoints), the two in this order)
 *   UART/USB transmitter:       psdtrace_device_tx_peek / psdtrace_device_tx_consume
 *
 * Rules: hello -> info (and a new session); telemetry once per period during a session; a
 * command (or heartbeat) re-arms the watchdog and, unless the force limit latched, enables the
 * motors; no command for watchdog_periods periods -> motors stop, status 0x02, stop(4); a force
 * ADC value with |value| > force_limit_adc -> motors stop, status 0x04, stop(2), latched until
 * the next hello; a host stop -> motors stop, status 0x08, stop(0) confirmation, no telemetry
 * until the next hello; a repeated stop outside a session changes nothing and is confirmed again. */

typedef struct {
  psdtrace_info info;          /**< answered to hello; joint_count J is the session's joint count */
  uint16_t watchdog_periods;   /**< control periods without a command before the motors stop (>= 1) */
  uint8_t force_limit_enabled; /**< 1: apply force_limit_adc */
  int32_t force_limit_adc;     /**< |force ADC| above this stops the motors, latched [counts] (>= 0) */
} psdtrace_device_options;

/** What the motors do during the period that starts. */
typedef struct {
  uint8_t in_session;        /**< a host said hello and has not stopped */
  uint8_t motors_enabled;
  uint8_t joint_count;
  uint16_t led_enable_mask;
  double joint_velocity[PSDTRACE_DEVICE_MAX_JOINTS];  /**< zeros unless motors_enabled */
} psdtrace_setpoints;

typedef struct {
  uint32_t periods;            /**< begin_period calls */
  uint32_t session_periods;    /**< periods inside a session (telemetry frames produced) */
  uint32_t commands_received;
  uint32_t rejected_commands;  /**< wrong joint count: answered with error 8 */
  uint32_t watchdog_stops;
  uint32_t force_limit_stops;
  uint32_t host_stops;
  uint32_t telemetry_dropped;  /**< no room in the TX ring: dropped whole */
  uint32_t tx_overflows;       /**< a non-telemetry frame found no room (lost) */
  uint32_t rx_overflows;       /**< bytes the RX ring had no room for (lost) */
  uint32_t oversized_payloads; /**< valid frames longer than PSDTRACE_DEVICE_RX_PAYLOAD_MAX */
} psdtrace_device_counters;

typedef struct {
  psdtrace_device_options options;
  psdtrace_receiver receiver;
  psdtrace_device_counters counters;
  uint32_t sequence;              /* the next frame's sequence number */
  uint32_t last_telemetry_sequence;
  uint32_t missed_periods;
  uint32_t bad_versions_answered;
  uint16_t led_enable_mask;
  uint8_t session;
  uint8_t motors_enabled;
  uint8_t status;
  uint8_t fresh_command;
  uint8_t in_period;              /* begin_period opened a period inside a session */
  uint8_t telemetry_sent;         /* lockstep: a telemetry awaits its command */
  uint8_t answered;               /* lockstep: that command arrived */
  double joint_velocity[PSDTRACE_DEVICE_MAX_JOINTS];
  /* receive ring: written by psdtrace_device_rx_push only, read by begin_period only */
  volatile uint32_t rx_head, rx_tail;
  uint8_t rx_ring[PSDTRACE_DEVICE_RX_RING];
  /* transmit ring: written by the session only, read by tx_peek / tx_consume only */
  volatile uint32_t tx_head, tx_tail;
  uint8_t tx_ring[PSDTRACE_DEVICE_TX_RING];
} psdtrace_device;

/** PSDTRACE_OK, or PSDTRACE_E_ARGUMENT / PSDTRACE_E_CAPACITY for options out of range
 * (joint count 0 or above the macro, watchdog_periods 0, negative force limit). */
int psdtrace_device_init(psdtrace_device *device, const psdtrace_device_options *options);
/** Receive callback (UART ISR, USB CDC): queues bytes for the control interrupt. Returns the
 * bytes taken (the rest did not fit and is counted in rx_overflows). */
size_t psdtrace_device_rx_push(psdtrace_device *device, const uint8_t *data, size_t length);
/** Free bytes in the receive ring (a host simulation reads no more than this). */
size_t psdtrace_device_rx_free(const psdtrace_device *device);
/** Start of a control period: handles the received frames, runs the watchdog, fills the
 * set-points to apply during the period. */
void psdtrace_device_begin_period(psdtrace_device *device, psdtrace_setpoints *setpoints);
/** End of a control period: the measurements of the period (joint/force counts must match the
 * info's J and force_channel_count; the status field is overwritten). Applies the force limit
 * and queues the telemetry frame if the period was inside a session. Returns 1 when the motors
 * were stopped by the force limit now (apply zero set-points at once), else 0. */
int psdtrace_device_end_period(psdtrace_device *device, const psdtrace_telemetry *measured);
/** end_period(measured) then begin_period(setpoints); measured may be NULL (nothing measured). */
void psdtrace_device_step(psdtrace_device *device, const psdtrace_telemetry *measured, psdtrace_setpoints *setpoints);
/** Stops the motors now for a device reason: sets status_bit, sends stop(reason). */
void psdtrace_device_stop_motors(psdtrace_device *device, uint8_t status_bit, uint8_t reason);
/** Lockstep (host simulation only): 1 when a session's next period may start, i.e. no telemetry
 * awaits its command or the command answering the last telemetry has arrived. */
int psdtrace_device_lockstep_ready(const psdtrace_device *device);
/** Handles the bytes queued by rx_push without starting a period (lockstep waits). */
void psdtrace_device_poll(psdtrace_device *device);
/** Transmitter: the contiguous queued bytes at the ring's tail (*data), their count. */
size_t psdtrace_device_tx_peek(const psdtrace_device *device, const uint8_t **data);
/** Transmitter: n bytes of the peeked ones were sent. */
void psdtrace_device_tx_consume(psdtrace_device *device, size_t n);
/** Bytes queued for the transmitter. */
size_t psdtrace_device_tx_pending(const psdtrace_device *device);

#ifdef __cplusplus
}
#endif

#endif /* PSDTRACE_DEVICE_H */
