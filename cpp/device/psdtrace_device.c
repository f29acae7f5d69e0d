/*
 * psdtrace_device.c -- see psdtrace_device.h. C99, no heap, no libc beyond <string.h>.
 */
#include "psdtrace_device.h"

#include <string.h>

#if PSDTRACE_DEVICE_RX_PAYLOAD_MAX < 64
#error "PSDTRACE_DEVICE_RX_PAYLOAD_MAX must be >= 64 (the fixed parts of every layout)"
#endif
#if PSDTRACE_DEVICE_RX_PAYLOAD_MAX > 65535
#error "PSDTRACE_DEVICE_RX_PAYLOAD_MAX must be <= 65535"
#endif
#if PSDTRACE_DEVICE_MAX_JOINTS < 1 || PSDTRACE_DEVICE_MAX_JOINTS > 255
#error "PSDTRACE_DEVICE_MAX_JOINTS must be in [1, 255]"
#endif
#if PSDTRACE_DEVICE_MAX_FORCE_CHANNELS < 1 || PSDTRACE_DEVICE_MAX_FORCE_CHANNELS > 255
#error "PSDTRACE_DEVICE_MAX_FORCE_CHANNELS must be in [1, 255]"
#endif
#if PSDTRACE_DEVICE_RX_RING < 2 || PSDTRACE_DEVICE_TX_RING < 64
#error "PSDTRACE_DEVICE_RX_RING must be >= 2 and PSDTRACE_DEVICE_TX_RING >= 64"
#endif

/* ---------------------------------------------------------------------------------------------
 * CRC-32 */

#if PSDTRACE_DEVICE_CRC_TABLE
static const uint32_t crc_table[256] = {
    0x00000000u, 0x77073096u, 0xee0e612cu, 0x990951bau, 0x076dc419u, 0x706af48fu,
    0xe963a535u, 0x9e6495a3u, 0x0edb8832u, 0x79dcb8a4u, 0xe0d5e91eu, 0x97d2d988u,
    0x09b64c2bu, 0x7eb17cbdu, 0xe7b82d07u, 0x90bf1d91u, 0x1db71064u, 0x6ab020f2u,
    0xf3b97148u, 0x84be41deu, 0x1adad47du, 0x6ddde4ebu, 0xf4d4b551u, 0x83d385c7u,
    0x136c9856u, 0x646ba8c0u, 0xfd62f97au, 0x8a65c9ecu, 0x14015c4fu, 0x63066cd9u,
    0xfa0f3d63u, 0x8d080df5u, 0x3b6e20c8u, 0x4c69105eu, 0xd56041e4u, 0xa2677172u,
    0x3c03e4d1u, 0x4b04d447u, 0xd20d85fdu, 0xa50ab56bu, 0x35b5a8fau, 0x42b2986cu,
    0xdbbbc9d6u, 0xacbcf940u, 0x32d86ce3u, 0x45df5c75u, 0xdcd60dcfu, 0xabd13d59u,
    0x26d930acu, 0x51de003au, 0xc8d75180u, 0xbfd06116u, 0x21b4f4b5u, 0x56b3c423u,
    0xcfba9599u, 0xb8bda50fu, 0x2802b89eu, 0x5f058808u, 0xc60cd9b2u, 0xb10be924u,
    0x2f6f7c87u, 0x58684c11u, 0xc1611dabu, 0xb6662d3du, 0x76dc4190u, 0x01db7106u,
    0x98d220bcu, 0xefd5102au, 0x71b18589u, 0x06b6b51fu, 0x9fbfe4a5u, 0xe8b8d433u,
    0x7807c9a2u, 0x0f00f934u, 0x9609a88eu, 0xe10e9818u, 0x7f6a0dbbu, 0x086d3d2du,
    0x91646c97u, 0xe6635c01u, 0x6b6b51f4u, 0x1c6c6162u, 0x856530d8u, 0xf262004eu,
    0x6c0695edu, 0x1b01a57bu, 0x8208f4c1u, 0xf50fc457u, 0x65b0d9c6u, 0x12b7e950u,
    0x8bbeb8eau, 0xfcb9887cu, 0x62dd1ddfu, 0x15da2d49u, 0x8cd37cf3u, 0xfbd44c65u,
    0x4db26158u, 0x3ab551ceu, 0xa3bc0074u, 0xd4bb30e2u, 0x4adfa541u, 0x3dd895d7u,
    0xa4d1c46du, 0xd3d6f4fbu, 0x4369e96au, 0x346ed9fcu, 0xad678846u, 0xda60b8d0u,
    0x44042d73u, 0x33031de5u, 0xaa0a4c5fu, 0xdd0d7cc9u, 0x5005713cu, 0x270241aau,
    0xbe0b1010u, 0xc90c2086u, 0x5768b525u, 0x206f85b3u, 0xb966d409u, 0xce61e49fu,
    0x5edef90eu, 0x29d9c998u, 0xb0d09822u, 0xc7d7a8b4u, 0x59b33d17u, 0x2eb40d81u,
    0xb7bd5c3bu, 0xc0ba6cadu, 0xedb88320u, 0x9abfb3b6u, 0x03b6e20cu, 0x74b1d29au,
    0xead54739u, 0x9dd277afu, 0x04db2615u, 0x73dc1683u, 0xe3630b12u, 0x94643b84u,
    0x0d6d6a3eu, 0x7a6a5aa8u, 0xe40ecf0bu, 0x9309ff9du, 0x0a00ae27u, 0x7d079eb1u,
    0xf00f9344u, 0x8708a3d2u, 0x1e01f268u, 0x6906c2feu, 0xf762575du, 0x806567cbu,
    0x196c3671u, 0x6e6b06e7u, 0xfed41b76u, 0x89d32be0u, 0x10da7a5au, 0x67dd4accu,
    0xf9b9df6fu, 0x8ebeeff9u, 0x17b7be43u, 0x60b08ed5u, 0xd6d6a3e8u, 0xa1d1937eu,
    0x38d8c2c4u, 0x4fdff252u, 0xd1bb67f1u, 0xa6bc5767u, 0x3fb506ddu, 0x48b2364bu,
    0xd80d2bdau, 0xaf0a1b4cu, 0x36034af6u, 0x41047a60u, 0xdf60efc3u, 0xa867df55u,
    0x316e8eefu, 0x4669be79u, 0xcb61b38cu, 0xbc66831au, 0x256fd2a0u, 0x5268e236u,
    0xcc0c7795u, 0xbb0b4703u, 0x220216b9u, 0x5505262fu, 0xc5ba3bbeu, 0xb2bd0b28u,
    0x2bb45a92u, 0x5cb36a04u, 0xc2d7ffa7u, 0xb5d0cf31u, 0x2cd99e8bu, 0x5bdeae1du,
    0x9b64c2b0u, 0xec63f226u, 0x756aa39cu, 0x026d930au, 0x9c0906a9u, 0xeb0e363fu,
    0x72076785u, 0x05005713u, 0x95bf4a82u, 0xe2b87a14u, 0x7bb12baeu, 0x0cb61b38u,
    0x92d28e9bu, 0xe5d5be0du, 0x7cdcefb7u, 0x0bdbdf21u, 0x86d3d2d4u, 0xf1d4e242u,
    0x68ddb3f8u, 0x1fda836eu, 0x81be16cdu, 0xf6b9265bu, 0x6fb077e1u, 0x18b74777u,
    0x88085ae6u, 0xff0f6a70u, 0x66063bcau, 0x11010b5cu, 0x8f659effu, 0xf862ae69u,
    0x616bffd3u, 0x166ccf45u, 0xa00ae278u, 0xd70dd2eeu, 0x4e048354u, 0x3903b3c2u,
    0xa7672661u, 0xd06016f7u, 0x4969474du, 0x3e6e77dbu, 0xaed16a4au, 0xd9d65adcu,
    0x40df0b66u, 0x37d83bf0u, 0xa9bcae53u, 0xdebb9ec5u, 0x47b2cf7fu, 0x30b5ffe9u,
    0xbdbdf21cu, 0xcabac28au, 0x53b39330u, 0x24b4a3a6u, 0xbad03605u, 0xcdd70693u,
    0x54de5729u, 0x23d967bfu, 0xb3667a2eu, 0xc4614ab8u, 0x5d681b02u, 0x2a6f2b94u,
    0xb40bbe37u, 0xc30c8ea1u, 0x5a05df1bu, 0x2d02ef8du,
};

uint32_t psdtrace_crc32_update_byte(uint32_t crc, uint8_t byte) {
  return crc_table[(crc ^ byte) & 0xFFu] ^ (crc >> 8);
}
#else
uint32_t psdtrace_crc32_update_byte(uint32_t crc, uint8_t byte) {
  int bit;
  crc ^= byte;
  for (bit = 0; bit < 8; ++bit) {
    crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc;
}
#endif

uint32_t psdtrace_crc32_update(uint32_t crc, const uint8_t *data, size_t length) {
  size_t i;
  for (i = 0; i < length; ++i) {
    crc = psdtrace_crc32_update_byte(crc, data[i]);
  }
  return crc;
}

uint32_t psdtrace_crc32(const uint8_t *data, size_t length) {
  return psdtrace_crc32_update(PSDTRACE_CRC32_INIT, data, length) ^ 0xFFFFFFFFu;
}

/* ---------------------------------------------------------------------------------------------
 * little-endian helpers */

static uint16_t get_u16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }

static uint32_t get_u32(const uint8_t *p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t get_u64(const uint8_t *p) { return (uint64_t)get_u32(p) | ((uint64_t)get_u32(p + 4) << 32); }

static double get_f64(const uint8_t *p) {
  uint64_t bits = get_u64(p);
  double value;
  memcpy(&value, &bits, sizeof value);
  return value;
}

int16_t psdtrace_read_i16le(const uint8_t *bytes) {
  uint16_t bits = get_u16(bytes);
  int16_t value;
  memcpy(&value, &bits, sizeof value);
  return value;
}

float psdtrace_read_f32le(const uint8_t *bytes) {
  uint32_t bits = get_u32(bytes);
  float value;
  memcpy(&value, &bits, sizeof value);
  return value;
}

/* ---------------------------------------------------------------------------------------------
 * COBS */

void psdtrace_cobs_decoder_reset(psdtrace_cobs_decoder *decoder) {
  decoder->remaining = 0;
  decoder->code = 0;
}

int psdtrace_cobs_decode_byte(psdtrace_cobs_decoder *decoder, uint8_t byte, uint8_t out[2]) {
  int n = 0;
  if (decoder->remaining == 0) { /* a code byte */
    if (decoder->code != 0 && decoder->code != 0xFF) out[n++] = 0; /* the previous block's implied zero */
    decoder->code = byte;
    decoder->remaining = (uint8_t)(byte - 1u);
  } else {
    out[n++] = byte;
    decoder->remaining--;
  }
  return n;
}

int psdtrace_cobs_decode_complete(const psdtrace_cobs_decoder *decoder) { return decoder->remaining == 0; }

/* ---------------------------------------------------------------------------------------------
 * writer */

static void emit_at(psdtrace_writer *w, size_t offset, uint8_t byte) {
  size_t index = w->start + offset;
  if (index >= w->capacity) index -= w->capacity;
  w->buffer[index] = byte;
}

static void raw_put(psdtrace_writer *w, uint8_t byte) {
  if (w->length >= w->limit) {
    w->overflow = 1;
    return;
  }
  emit_at(w, w->length, byte);
  w->length++;
}

static void open_block(psdtrace_writer *w) {
  w->code_at = w->length;
  raw_put(w, 1);
  w->code = 1;
  w->block_open = 1;
}

static void close_block(psdtrace_writer *w, uint8_t code) {
  if (w->code_at < w->length) emit_at(w, w->code_at, code);
}

static void cobs_put(psdtrace_writer *w, uint8_t byte) {
  if (!w->block_open) open_block(w);
  if (byte == 0) {
    close_block(w, w->code);
    open_block(w);
    return;
  }
  raw_put(w, byte);
  if (++w->code == 0xFF) {
    close_block(w, 0xFF);
    w->block_open = 0;
  }
}


size_t psdtrace_cobs_encode(const uint8_t *data, size_t length, uint8_t *out, size_t capacity) {
  psdtrace_writer writer;
  size_t i;
  psdtrace_writer_init_payload(&writer, out, capacity);
  if (length == 0) open_block(&writer);
  for (i = 0; i < length; ++i) cobs_put(&writer, data[i]);
  if (writer.block_open) close_block(&writer, writer.code);
  return writer.overflow ? 0 : writer.length;
}

static void framed_put(psdtrace_writer *w, uint8_t byte) {
  w->crc = psdtrace_crc32_update_byte(w->crc, byte);
  cobs_put(w, byte);
}

void psdtrace_writer_init_payload(psdtrace_writer *writer, uint8_t *out, size_t capacity) {
  memset(writer, 0, sizeof *writer);
  writer->buffer = out;
  writer->capacity = capacity;
  writer->limit = capacity;
}

void psdtrace_frame_begin(psdtrace_writer *writer, uint8_t *out, size_t capacity, size_t start, size_t limit,
                          uint8_t message_type, uint32_t sequence, uint16_t payload_length) {
  memset(writer, 0, sizeof *writer);
  writer->buffer = out;
  writer->capacity = capacity;
  writer->start = start < capacity ? start : 0;
  writer->limit = limit;
  writer->framed = 1;
  writer->crc = PSDTRACE_CRC32_INIT;
  writer->payload_expected = payload_length;
  framed_put(writer, PSDTRACE_PROTOCOL_VERSION);
  framed_put(writer, message_type);
  framed_put(writer, (uint8_t)(payload_length & 0xFFu));
  framed_put(writer, (uint8_t)(payload_length >> 8));
  framed_put(writer, (uint8_t)(sequence & 0xFFu));
  framed_put(writer, (uint8_t)((sequence >> 8) & 0xFFu));
  framed_put(writer, (uint8_t)((sequence >> 16) & 0xFFu));
  framed_put(writer, (uint8_t)(sequence >> 24));
}

void psdtrace_writer_put(psdtrace_writer *writer, uint8_t byte) {
  if (writer->framed) {
    writer->payload_written++;
    framed_put(writer, byte);
  } else {
    raw_put(writer, byte);
  }
}

void psdtrace_writer_write(psdtrace_writer *writer, const uint8_t *data, size_t length) {
  size_t i;
  for (i = 0; i < length; ++i) psdtrace_writer_put(writer, data[i]);
}

size_t psdtrace_frame_end(psdtrace_writer *writer) {
  uint32_t crc = writer->crc ^ 0xFFFFFFFFu;
  int i;
  if (!writer->framed || writer->payload_written != writer->payload_expected) return 0;
  for (i = 0; i < 4; ++i) cobs_put(writer, (uint8_t)((crc >> (8 * i)) & 0xFFu));
  if (writer->block_open) close_block(writer, writer->code);
  raw_put(writer, 0);
  return writer->overflow ? 0 : writer->length;
}

static void put_u16(psdtrace_writer *w, uint16_t value) {
  psdtrace_writer_put(w, (uint8_t)(value & 0xFFu));
  psdtrace_writer_put(w, (uint8_t)(value >> 8));
}

static void put_u32(psdtrace_writer *w, uint32_t value) {
  int i;
  for (i = 0; i < 4; ++i) psdtrace_writer_put(w, (uint8_t)((value >> (8 * i)) & 0xFFu));
}

static void put_u64(psdtrace_writer *w, uint64_t value) {
  put_u32(w, (uint32_t)(value & 0xFFFFFFFFu));
  put_u32(w, (uint32_t)(value >> 32));
}

static void put_i32(psdtrace_writer *w, int32_t value) {
  uint32_t bits;
  memcpy(&bits, &value, sizeof bits);
  put_u32(w, bits);
}

static void put_f32(psdtrace_writer *w, float value) {
  uint32_t bits;
  memcpy(&bits, &value, sizeof bits);
  put_u32(w, bits);
}

static void put_f64(psdtrace_writer *w, double value) {
  uint64_t bits;
  memcpy(&bits, &value, sizeof bits);
  put_u64(w, bits);
}

static void put_i16(psdtrace_writer *w, int16_t value) {
  uint16_t bits;
  memcpy(&bits, &value, sizeof bits);
  put_u16(w, bits);
}

/* ---------------------------------------------------------------------------------------------
 * messages */

size_t psdtrace_hello_payload_size(const psdtrace_hello *message) { return 1u + message->host_length; }

size_t psdtrace_info_payload_size(const psdtrace_info *message) {
  return 40u + 4u * message->joint_count + 1u + message->device_id_length + 1u + message->firmware_version_length;
}

size_t psdtrace_telemetry_payload_size(const psdtrace_telemetry *message) {
  size_t value_size = message->psd_format == PSDTRACE_PSD_AMPLITUDE_FLOAT32 ? 4u : 2u;
  return 24u + 4u * ((size_t)message->joint_count + message->force_channel_count) +
         value_size * (size_t)message->psd_row_count * message->psd_channel_count;
}

size_t psdtrace_command_payload_size(const psdtrace_command *message) { return 8u + 8u * message->joint_count; }

size_t psdtrace_error_payload_size(const psdtrace_error *message) { return 4u + (size_t)message->text_length; }

int psdtrace_write_hello(psdtrace_writer *writer, const psdtrace_hello *message) {
  if (message->host_length && !message->host) return PSDTRACE_E_ARGUMENT;
  psdtrace_writer_put(writer, message->host_length);
  psdtrace_writer_write(writer, message->host, message->host_length);
  return PSDTRACE_OK;
}

int psdtrace_write_info(psdtrace_writer *writer, const psdtrace_info *message) {
  uint8_t j;
  if (message->joint_count > PSDTRACE_DEVICE_MAX_JOINTS) return PSDTRACE_E_CAPACITY;
  if ((message->device_id_length && !message->device_id) ||
      (message->firmware_version_length && !message->firmware_version)) {
    return PSDTRACE_E_ARGUMENT;
  }
  psdtrace_writer_put(writer, message->joint_count);
  psdtrace_writer_put(writer, message->force_channel_count);
  psdtrace_writer_put(writer, message->psd_channel_count);
  psdtrace_writer_put(writer, message->led_slot_count);
  psdtrace_writer_put(writer, message->psd_format);
  psdtrace_writer_put(writer, message->psd_adc_bits);
  psdtrace_writer_put(writer, message->force_adc_bits);
  psdtrace_writer_put(writer, 0);
  put_u16(writer, message->psd_samples_per_telemetry);
  put_u16(writer, 0);
  put_u32(writer, message->psd_samples_per_slot);
  put_f64(writer, message->control_rate);
  put_f64(writer, message->psd_sample_rate);
  put_f64(writer, message->led_modulation_frequency);
  for (j = 0; j < message->joint_count; ++j) put_u32(writer, message->encoder_counts_per_revolution[j]);
  psdtrace_writer_put(writer, message->device_id_length);
  psdtrace_writer_write(writer, message->device_id, message->device_id_length);
  psdtrace_writer_put(writer, message->firmware_version_length);
  psdtrace_writer_write(writer, message->firmware_version, message->firmware_version_length);
  return PSDTRACE_OK;
}

int psdtrace_write_telemetry(psdtrace_writer *writer, const psdtrace_telemetry *message) {
  size_t i, values = (size_t)message->psd_row_count * message->psd_channel_count;
  uint8_t j;
  if (message->joint_count > PSDTRACE_DEVICE_MAX_JOINTS ||
      message->force_channel_count > PSDTRACE_DEVICE_MAX_FORCE_CHANNELS) {
    return PSDTRACE_E_CAPACITY;
  }
  if (message->psd_format > PSDTRACE_PSD_AMPLITUDE_FLOAT32) return PSDTRACE_E_ARGUMENT;
  if (values && ((message->psd_format == PSDTRACE_PSD_RAW_INT16 && !message->psd_raw) ||
                 (message->psd_format == PSDTRACE_PSD_AMPLITUDE_FLOAT32 && !message->psd_amplitude))) {
    return PSDTRACE_E_ARGUMENT;
  }
  if (psdtrace_telemetry_payload_size(message) > PSDTRACE_MAX_PAYLOAD) return PSDTRACE_E_ARGUMENT;
  put_u64(writer, message->device_time_us);
  put_u64(writer, message->psd_first_sample);
  psdtrace_writer_put(writer, message->joint_count);
  psdtrace_writer_put(writer, message->force_channel_count);
  psdtrace_writer_put(writer, message->psd_format);
  psdtrace_writer_put(writer, message->led_slot);
  put_u16(writer, message->psd_row_count);
  psdtrace_writer_put(writer, message->status);
  psdtrace_writer_put(writer, message->psd_channel_count);
  for (j = 0; j < message->joint_count; ++j) put_i32(writer, message->encoder_counts[j]);
  for (j = 0; j < message->force_channel_count; ++j) put_i32(writer, message->force_adc[j]);
  if (message->psd_format == PSDTRACE_PSD_RAW_INT16) {
    for (i = 0; i < values; ++i) put_i16(writer, message->psd_raw[i]);
  } else {
    for (i = 0; i < values; ++i) put_f32(writer, message->psd_amplitude[i]);
  }
  return PSDTRACE_OK;
}

int psdtrace_write_command(psdtrace_writer *writer, const psdtrace_command *message) {
  uint8_t j;
  if (message->joint_count > PSDTRACE_DEVICE_MAX_JOINTS) return PSDTRACE_E_CAPACITY;
  put_u32(writer, message->reference_sequence);
  psdtrace_writer_put(writer, message->joint_count);
  psdtrace_writer_put(writer, 0);
  put_u16(writer, message->led_enable_mask);
  for (j = 0; j < message->joint_count; ++j) put_f64(writer, message->joint_velocity[j]);
  return PSDTRACE_OK;
}

int psdtrace_write_stop(psdtrace_writer *writer, const psdtrace_stop *message) {
  psdtrace_writer_put(writer, message->reason);
  psdtrace_writer_put(writer, 0);
  psdtrace_writer_put(writer, 0);
  psdtrace_writer_put(writer, 0);
  return PSDTRACE_OK;
}

int psdtrace_write_heartbeat(psdtrace_writer *writer, const psdtrace_heartbeat *message) {
  put_u64(writer, message->sender_time_us);
  return PSDTRACE_OK;
}

int psdtrace_write_error(psdtrace_writer *writer, const psdtrace_error *message) {
  if (message->text_length > PSDTRACE_MAX_PAYLOAD - 4u) return PSDTRACE_E_ARGUMENT;
  if (message->text_length && !message->text) return PSDTRACE_E_ARGUMENT;
  put_u16(writer, message->code);
  put_u16(writer, message->text_length);
  psdtrace_writer_write(writer, message->text, message->text_length);
  return PSDTRACE_OK;
}

/* size and writer of one message type; 0 size and -1 writer for an unknown type */
static size_t payload_size(uint8_t type, const void *message) {
  switch (type) {
    case PSDTRACE_HELLO: return psdtrace_hello_payload_size((const psdtrace_hello *)message);
    case PSDTRACE_INFO: return psdtrace_info_payload_size((const psdtrace_info *)message);
    case PSDTRACE_TELEMETRY: return psdtrace_telemetry_payload_size((const psdtrace_telemetry *)message);
    case PSDTRACE_COMMAND: return psdtrace_command_payload_size((const psdtrace_command *)message);
    case PSDTRACE_STOP: return PSDTRACE_STOP_PAYLOAD_SIZE;
    case PSDTRACE_HEARTBEAT: return PSDTRACE_HEARTBEAT_PAYLOAD_SIZE;
    case PSDTRACE_ERROR: return psdtrace_error_payload_size((const psdtrace_error *)message);
    default: return 0;
  }
}

static int write_payload(psdtrace_writer *w, uint8_t type, const void *message) {
  switch (type) {
    case PSDTRACE_HELLO: return psdtrace_write_hello(w, (const psdtrace_hello *)message);
    case PSDTRACE_INFO: return psdtrace_write_info(w, (const psdtrace_info *)message);
    case PSDTRACE_TELEMETRY: return psdtrace_write_telemetry(w, (const psdtrace_telemetry *)message);
    case PSDTRACE_COMMAND: return psdtrace_write_command(w, (const psdtrace_command *)message);
    case PSDTRACE_STOP: return psdtrace_write_stop(w, (const psdtrace_stop *)message);
    case PSDTRACE_HEARTBEAT: return psdtrace_write_heartbeat(w, (const psdtrace_heartbeat *)message);
    case PSDTRACE_ERROR: return psdtrace_write_error(w, (const psdtrace_error *)message);
    default: return PSDTRACE_E_ARGUMENT;
  }
}

/* a frame into a ring (or linear buffer) at start, at most limit bytes: its length or 0 */
static size_t encode_into(uint8_t type, const void *message, uint32_t sequence, uint8_t *buffer, size_t capacity,
                          size_t start, size_t limit) {
  psdtrace_writer writer;
  size_t size = payload_size(type, message);
  if (size > PSDTRACE_MAX_PAYLOAD || type < PSDTRACE_HELLO || type > PSDTRACE_ERROR) return 0;
  psdtrace_frame_begin(&writer, buffer, capacity, start, limit, type, sequence, (uint16_t)size);
  if (write_payload(&writer, type, message) != PSDTRACE_OK) return 0;
  return psdtrace_frame_end(&writer);
}

size_t psdtrace_encode_message(uint8_t message_type, const void *message, uint32_t sequence, uint8_t *out,
                               size_t capacity) {
  return encode_into(message_type, message, sequence, out, capacity, 0, capacity);
}

long psdtrace_pack_message(uint8_t message_type, const void *message, uint8_t *out, size_t capacity) {
  psdtrace_writer writer;
  int result;
  psdtrace_writer_init_payload(&writer, out, capacity);
  result = write_payload(&writer, message_type, message);
  if (result != PSDTRACE_OK) return result;
  if (writer.overflow) return PSDTRACE_E_CAPACITY;
  return (long)writer.length;
}

int psdtrace_unpack_hello(const uint8_t *payload, size_t length, psdtrace_hello *out) {
  if (length < 1 || length != 1u + payload[0]) return PSDTRACE_E_LENGTH;
  out->host_length = payload[0];
  out->host = payload + 1;
  return PSDTRACE_OK;
}

int psdtrace_unpack_info(const uint8_t *payload, size_t length, psdtrace_info *out) {
  size_t offset, j;
  uint8_t joints;
  if (length < 40) return PSDTRACE_E_LENGTH;
  joints = payload[0];
  offset = 40u + 4u * joints;
  if (offset >= length) return PSDTRACE_E_LENGTH;
  out->device_id_length = payload[offset];
  out->device_id = payload + offset + 1;
  offset += 1u + payload[offset];
  if (offset >= length) return PSDTRACE_E_LENGTH;
  out->firmware_version_length = payload[offset];
  out->firmware_version = payload + offset + 1;
  offset += 1u + payload[offset];
  if (offset != length) return PSDTRACE_E_LENGTH;
  if (joints > PSDTRACE_DEVICE_MAX_JOINTS) return PSDTRACE_E_CAPACITY;
  out->joint_count = joints;
  out->force_channel_count = payload[1];
  out->psd_channel_count = payload[2];
  out->led_slot_count = payload[3];
  out->psd_format = payload[4];
  out->psd_adc_bits = payload[5];
  out->force_adc_bits = payload[6];
  out->psd_samples_per_telemetry = get_u16(payload + 8);
  out->psd_samples_per_slot = get_u32(payload + 12);
  out->control_rate = get_f64(payload + 16);
  out->psd_sample_rate = get_f64(payload + 24);
  out->led_modulation_frequency = get_f64(payload + 32);
  for (j = 0; j < PSDTRACE_DEVICE_MAX_JOINTS; ++j) {
    out->encoder_counts_per_revolution[j] = j < joints ? get_u32(payload + 40 + 4 * j) : 0u;
  }
  return PSDTRACE_OK;
}

/* the telemetry layout rule, from its 24 fixed bytes */
static int telemetry_layout_ok(const uint8_t *fixed, uint32_t length) {
  uint32_t value_size, expected;
  if (length < 24) return 0;
  if (fixed[18] > PSDTRACE_PSD_AMPLITUDE_FLOAT32) return 0;
  value_size = fixed[18] ? 4u : 2u;
  expected = 24u + 4u * ((uint32_t)fixed[16] + fixed[17]) + value_size * (uint32_t)get_u16(fixed + 20) * fixed[23];
  return length == expected;
}

int psdtrace_unpack_telemetry(const uint8_t *payload, size_t length, psdtrace_telemetry *out) {
  size_t j, offset = 24;
  if (length > 0xFFFFFFFFu || !telemetry_layout_ok(payload, (uint32_t)length)) return PSDTRACE_E_LENGTH;
  if (payload[16] > PSDTRACE_DEVICE_MAX_JOINTS || payload[17] > PSDTRACE_DEVICE_MAX_FORCE_CHANNELS) {
    return PSDTRACE_E_CAPACITY;
  }
  out->device_time_us = get_u64(payload);
  out->psd_first_sample = get_u64(payload + 8);
  out->joint_count = payload[16];
  out->force_channel_count = payload[17];
  out->psd_format = payload[18];
  out->led_slot = payload[19];
  out->psd_row_count = get_u16(payload + 20);
  out->status = payload[22];
  out->psd_channel_count = payload[23];
  for (j = 0; j < PSDTRACE_DEVICE_MAX_JOINTS; ++j) {
    out->encoder_counts[j] = j < out->joint_count ? (int32_t)get_u32(payload + offset + 4 * j) : 0;
  }
  offset += 4u * out->joint_count;
  for (j = 0; j < PSDTRACE_DEVICE_MAX_FORCE_CHANNELS; ++j) {
    out->force_adc[j] = j < out->force_channel_count ? (int32_t)get_u32(payload + offset + 4 * j) : 0;
  }
  offset += 4u * out->force_channel_count;
  out->psd_raw = NULL;
  out->psd_amplitude = NULL;
  out->psd_wire = payload + offset;
  return PSDTRACE_OK;
}

int psdtrace_unpack_command(const uint8_t *payload, size_t length, psdtrace_command *out) {
  size_t j;
  if (length < 8 || length != 8u + 8u * payload[4]) return PSDTRACE_E_LENGTH;
  if (payload[4] > PSDTRACE_DEVICE_MAX_JOINTS) return PSDTRACE_E_CAPACITY;
  out->reference_sequence = get_u32(payload);
  out->joint_count = payload[4];
  out->led_enable_mask = get_u16(payload + 6);
  for (j = 0; j < PSDTRACE_DEVICE_MAX_JOINTS; ++j) {
    out->joint_velocity[j] = j < out->joint_count ? get_f64(payload + 8 + 8 * j) : 0.0;
  }
  return PSDTRACE_OK;
}

int psdtrace_unpack_stop(const uint8_t *payload, size_t length, psdtrace_stop *out) {
  if (length != 4) return PSDTRACE_E_LENGTH;
  out->reason = payload[0];
  return PSDTRACE_OK;
}

int psdtrace_unpack_heartbeat(const uint8_t *payload, size_t length, psdtrace_heartbeat *out) {
  if (length != 8) return PSDTRACE_E_LENGTH;
  out->sender_time_us = get_u64(payload);
  return PSDTRACE_OK;
}

int psdtrace_unpack_error(const uint8_t *payload, size_t length, psdtrace_error *out) {
  if (length < 4 || length != 4u + get_u16(payload + 2)) return PSDTRACE_E_LENGTH;
  out->code = get_u16(payload);
  out->text_length = get_u16(payload + 2);
  out->text = payload + 4;
  return PSDTRACE_OK;
}

/* ---------------------------------------------------------------------------------------------
 * receiver */

static void chunk_reset(psdtrace_receiver *rx) {
  psdtrace_cobs_decoder_reset(&rx->cobs);
  rx->encoded_length = 0;
  rx->decoded_length = 0;
  rx->crc = PSDTRACE_CRC32_INIT;
  rx->info_text1_at = 0xFFFFFFFFu;
  rx->info_text2_at = 0xFFFFFFFFu;
  rx->info_end = 0xFFFFFFFFu;
  rx->discarding = 0;
}

void psdtrace_receiver_init(psdtrace_receiver *receiver) {
  memset(receiver, 0, sizeof *receiver);
  receiver->stats.last_bad_version = -1;
  receiver->stats.last_unknown_type = -1;
  chunk_reset(receiver);
}

void psdtrace_receiver_reset_sequence(psdtrace_receiver *receiver) { receiver->has_last_sequence = 0; }

uint32_t psdtrace_receiver_pending_bytes(const psdtrace_receiver *receiver) {
  return receiver->discarding ? 0u : receiver->encoded_length;
}

uint32_t psdtrace_decoder_errors(const psdtrace_decoder_stats *stats) {
  return stats->oversize + stats->cobs_errors + stats->length_errors + stats->crc_errors + stats->bad_versions +
         stats->unknown_types;
}

/* a byte of header || payload (the CRC's 4 bytes never get here: they wait in the tail) */
static void body_byte(psdtrace_receiver *rx, uint8_t byte, uint32_t index) {
  uint32_t j;
  rx->crc = psdtrace_crc32_update_byte(rx->crc, byte);
  if (index < PSDTRACE_HEADER_SIZE) {
    rx->header[index] = byte;
    return;
  }
  j = index - PSDTRACE_HEADER_SIZE;
  if (j < PSDTRACE_DEVICE_RX_PAYLOAD_MAX) rx->payload[j] = byte;
  if (rx->header[1] == PSDTRACE_INFO) { /* where the two texts of an info sit, beyond any buffer */
    if (j == 0) {
      rx->info_text1_at = 40u + 4u * byte;
    } else if (j == rx->info_text1_at) {
      rx->info_text2_at = j + 1u + byte;
    } else if (j == rx->info_text2_at) {
      rx->info_end = j + 1u + byte;
    }
  }
}

static void decoded_byte(psdtrace_receiver *rx, uint8_t byte) {
  uint32_t k = rx->decoded_length;
  if (k >= 4) body_byte(rx, rx->tail[k & 3u], k - 4u);
  rx->tail[k & 3u] = byte;
  rx->decoded_length = k + 1u;
}

/* FrameDecoder's payload layout rules (protocol.py _unpack_*), from the stored prefix */
static int layout_ok(const psdtrace_receiver *rx, uint8_t type, uint32_t length) {
  const uint8_t *p = rx->payload;
  switch (type) {
    case PSDTRACE_HELLO: return length >= 1 && length == 1u + p[0];
    case PSDTRACE_INFO:
      return length >= 40 && rx->info_text1_at < length && rx->info_text2_at < length && rx->info_end == length;
    case PSDTRACE_TELEMETRY: return telemetry_layout_ok(p, length);
    case PSDTRACE_COMMAND: return length >= 8 && length == 8u + 8u * p[4];
    case PSDTRACE_STOP: return length == 4;
    case PSDTRACE_HEARTBEAT: return length == 8;
    case PSDTRACE_ERROR: return length >= 4 && length == 4u + get_u16(p + 2);
    default: return 0;
  }
}

static int finish_chunk(psdtrace_receiver *rx, psdtrace_frame *frame) {
  psdtrace_decoder_stats *stats = &rx->stats;
  uint32_t n = rx->decoded_length, length, received_crc, sequence, step;
  uint8_t version, type;
  if (!psdtrace_cobs_decode_complete(&rx->cobs)) {
    stats->cobs_errors++;
    return 0;
  }
  if (n < PSDTRACE_HEADER_SIZE + PSDTRACE_CRC_SIZE) {
    stats->length_errors++;
    return 0;
  }
  length = get_u16(rx->header + 2);
  if (length != n - PSDTRACE_HEADER_SIZE - PSDTRACE_CRC_SIZE) {
    stats->length_errors++;
    return 0;
  }
  received_crc = (uint32_t)rx->tail[n & 3u] | ((uint32_t)rx->tail[(n + 1u) & 3u] << 8) |
                 ((uint32_t)rx->tail[(n + 2u) & 3u] << 16) | ((uint32_t)rx->tail[(n + 3u) & 3u] << 24);
  if ((rx->crc ^ 0xFFFFFFFFu) != received_crc) {
    stats->crc_errors++;
    return 0;
  }
  version = rx->header[0];
  type = rx->header[1];
  if (version != PSDTRACE_PROTOCOL_VERSION) {
    stats->bad_versions++;
    stats->last_bad_version = version;
    return 0;
  }
  if (type < PSDTRACE_HELLO || type > PSDTRACE_ERROR) {
    stats->unknown_types++;
    stats->last_unknown_type = type;
    return 0;
  }
  if (!layout_ok(rx, type, length)) {
    stats->length_errors++;
    return 0;
  }
  sequence = get_u32(rx->header + 4);
  if (rx->has_last_sequence) {
    step = sequence - rx->last_sequence;
    if (step == 0 || step > 0x7FFFFFFFu) {
      stats->sequence_resets++;
    } else {
      stats->sequence_gaps += step - 1u;
    }
  }
  rx->last_sequence = sequence;
  rx->has_last_sequence = 1;
  stats->frames++;
  frame->message_type = type;
  frame->sequence = sequence;
  frame->payload = rx->payload;
  frame->payload_length = (uint16_t)length;
  frame->stored_length = (uint16_t)(length < PSDTRACE_DEVICE_RX_PAYLOAD_MAX ? length : PSDTRACE_DEVICE_RX_PAYLOAD_MAX);
  return 1;
}

int psdtrace_receiver_push(psdtrace_receiver *receiver, uint8_t byte, psdtrace_frame *frame) {
  uint8_t decoded[2];
  int n, i, result = 0;
  receiver->stats.bytes++;
  if (byte != 0) {
    if (receiver->discarding) return 0;
    if (++receiver->encoded_length > PSDTRACE_DEVICE_MAX_ENCODED_FRAME) {
      receiver->stats.oversize++;
      receiver->discarding = 1;
      return 0;
    }
    n = psdtrace_cobs_decode_byte(&receiver->cobs, byte, decoded);
    for (i = 0; i < n; ++i) decoded_byte(receiver, decoded[i]);
    return 0;
  }
  if (!receiver->discarding && receiver->encoded_length > 0) result = finish_chunk(receiver, frame);
  chunk_reset(receiver);
  return result;
}

/* ---------------------------------------------------------------------------------------------
 * device session */

#ifndef PSDTRACE_DEVICE_BARRIER
#define PSDTRACE_DEVICE_BARRIER() ((void)0)
#endif

int psdtrace_device_init(psdtrace_device *device, const psdtrace_device_options *options) {
  if (options->info.joint_count < 1 || options->info.joint_count > PSDTRACE_DEVICE_MAX_JOINTS ||
      options->info.force_channel_count > PSDTRACE_DEVICE_MAX_FORCE_CHANNELS) {
    return PSDTRACE_E_CAPACITY;
  }
  if (options->watchdog_periods < 1 || options->force_limit_adc < 0) return PSDTRACE_E_ARGUMENT;
  if (PSDTRACE_ENCODED_SIZE(psdtrace_info_payload_size(&options->info)) > PSDTRACE_DEVICE_TX_RING - 1u) {
    return PSDTRACE_E_CAPACITY;
  }
  memset(device, 0, sizeof *device);
  device->options = *options;
  psdtrace_receiver_init(&device->receiver);
  return PSDTRACE_OK;
}

size_t psdtrace_device_rx_free(const psdtrace_device *device) {
  uint32_t head = device->rx_head, tail = device->rx_tail;
  uint32_t used = head >= tail ? head - tail : head + PSDTRACE_DEVICE_RX_RING - tail;
  return PSDTRACE_DEVICE_RX_RING - 1u - used;
}

size_t psdtrace_device_rx_push(psdtrace_device *device, const uint8_t *data, size_t length) {
  uint32_t head = device->rx_head, tail = device->rx_tail, next;
  size_t taken = 0;
  while (taken < length) {
    next = head + 1u;
    if (next == PSDTRACE_DEVICE_RX_RING) next = 0;
    if (next == tail) break;
    device->rx_ring[head] = data[taken++];
    head = next;
  }
  PSDTRACE_DEVICE_BARRIER();
  device->rx_head = head;
  device->counters.rx_overflows += (uint32_t)(length - taken);
  return taken;
}

size_t psdtrace_device_tx_pending(const psdtrace_device *device) {
  uint32_t head = device->tx_head, tail = device->tx_tail;
  return head >= tail ? head - tail : head + PSDTRACE_DEVICE_TX_RING - tail;
}

size_t psdtrace_device_tx_peek(const psdtrace_device *device, const uint8_t **data) {
  uint32_t head = device->tx_head, tail = device->tx_tail;
  PSDTRACE_DEVICE_BARRIER();
  *data = device->tx_ring + tail;
  return head >= tail ? head - tail : PSDTRACE_DEVICE_TX_RING - tail;
}

void psdtrace_device_tx_consume(psdtrace_device *device, size_t n) {
  uint32_t tail = device->tx_tail;
  size_t available = psdtrace_device_tx_pending(device);
  if (n > available) n = available;
  tail += (uint32_t)n;
  if (tail >= PSDTRACE_DEVICE_TX_RING) tail -= PSDTRACE_DEVICE_TX_RING;
  device->tx_tail = tail;
}

/* queues one frame whole, or nothing; 1 if queued */
static int send(psdtrace_device *device, uint8_t type, const void *message, int droppable) {
  uint32_t head = device->tx_head;
  size_t free_bytes = PSDTRACE_DEVICE_TX_RING - 1u - psdtrace_device_tx_pending(device);
  size_t length = encode_into(type, message, device->sequence, device->tx_ring, PSDTRACE_DEVICE_TX_RING, head,
                              free_bytes);
  if (length == 0) {
    if (droppable) {
      device->counters.telemetry_dropped++;
    } else {
      device->counters.tx_overflows++;
    }
    return 0;
  }
  head += (uint32_t)length;
  if (head >= PSDTRACE_DEVICE_TX_RING) head -= PSDTRACE_DEVICE_TX_RING;
  PSDTRACE_DEVICE_BARRIER();
  device->tx_head = head;
  device->sequence++;
  return 1;
}

/* decimal digits of value into out, their count */
static size_t put_decimal(uint8_t *out, unsigned value) {
  uint8_t digits[10];
  size_t n = 0, i;
  do {
    digits[n++] = (uint8_t)('0' + value % 10u);
    value /= 10u;
  } while (value && n < sizeof digits);
  for (i = 0; i < n; ++i) out[i] = digits[n - 1u - i];
  return n;
}

static size_t put_text(uint8_t *out, const char *text) {
  size_t n = strlen(text);
  memcpy(out, text, n);
  return n;
}

static void send_error(psdtrace_device *device, uint16_t code, const uint8_t *text, size_t length) {
  psdtrace_error error;
  error.code = code;
  error.text = text;
  error.text_length = (uint16_t)length;
  send(device, PSDTRACE_ERROR, &error, 0);
}

void psdtrace_device_stop_motors(psdtrace_device *device, uint8_t status_bit, uint8_t reason) {
  psdtrace_stop stop;
  size_t j;
  device->motors_enabled = 0;
  for (j = 0; j < PSDTRACE_DEVICE_MAX_JOINTS; ++j) device->joint_velocity[j] = 0.0;
  device->status = (uint8_t)((device->status & ~PSDTRACE_STATUS_MOTORS_ENABLED) | status_bit);
  stop.reason = reason;
  send(device, PSDTRACE_STOP, &stop, 0);
}

static void handle_command(psdtrace_device *device, const psdtrace_frame *frame) {
  psdtrace_command command;
  uint8_t text[64];
  size_t n = 0, j;
  int result = psdtrace_unpack_command(frame->payload, frame->payload_length, &command);
  uint8_t joints = frame->payload[4];
  if (result != PSDTRACE_OK || joints != device->options.info.joint_count) {
    device->counters.rejected_commands++;
    n += put_text(text + n, "command has ");
    n += put_decimal(text + n, joints);
    n += put_text(text + n, " joints, device has ");
    n += put_decimal(text + n, device->options.info.joint_count);
    send_error(device, PSDTRACE_ERROR_BAD_COMMAND, text, n);
    return;
  }
  device->counters.commands_received++;
  for (j = 0; j < PSDTRACE_DEVICE_MAX_JOINTS; ++j) device->joint_velocity[j] = command.joint_velocity[j];
  device->fresh_command = 1;
  if (device->telemetry_sent && command.reference_sequence == device->last_telemetry_sequence) device->answered = 1;
  device->led_enable_mask = command.led_enable_mask;
}

static void handle_frame(psdtrace_device *device, const psdtrace_frame *frame) {
  if (frame->stored_length < frame->payload_length) { /* valid, but longer than this build keeps */
    device->counters.oversized_payloads++;
    return;
  }
  switch (frame->message_type) {
    case PSDTRACE_HELLO:
      device->session = 1;
      device->telemetry_sent = 0;
      device->answered = 0;
      device->missed_periods = 0;
      device->status &= (uint8_t)~(PSDTRACE_STATUS_FORCE_LIMIT_STOPPED | PSDTRACE_STATUS_HOST_STOPPED |
                                   PSDTRACE_STATUS_WATCHDOG_STOPPED);
      send(device, PSDTRACE_INFO, &device->options.info, 0);
      break;
    case PSDTRACE_COMMAND: handle_command(device, frame); break;
    case PSDTRACE_HEARTBEAT: device->fresh_command = 1; break;
    case PSDTRACE_STOP: /* stops, confirms; a repeated stop only confirms again */
      device->session = 0;
      device->counters.host_stops++;
      psdtrace_device_stop_motors(device, PSDTRACE_STATUS_HOST_STOPPED, PSDTRACE_STOP_HOST_REQUEST);
      break;
    default: break; /* info, telemetry, error: nothing to do on a device */
  }
}

void psdtrace_device_poll(psdtrace_device *device) {
  uint32_t tail = device->rx_tail, head = device->rx_head;
  psdtrace_frame frame;
  psdtrace_decoder_stats *stats = &device->receiver.stats;
  PSDTRACE_DEVICE_BARRIER();
  while (tail != head) {
    uint8_t byte = device->rx_ring[tail];
    if (++tail == PSDTRACE_DEVICE_RX_RING) tail = 0;
    if (psdtrace_receiver_push(&device->receiver, byte, &frame)) handle_frame(device, &frame);
  }
  device->rx_tail = tail;
  if (stats->bad_versions != device->bad_versions_answered) { /* say so, in our version */
    uint8_t text[64];
    size_t n = 0;
    device->bad_versions_answered = stats->bad_versions;
    n += put_text(text + n, "this device speaks protocol version 1 (got ");
    n += put_decimal(text + n, (unsigned)stats->last_bad_version);
    n += put_text(text + n, ")");
    send_error(device, PSDTRACE_ERROR_BAD_VERSION, text, n);
  }
}

void psdtrace_device_begin_period(psdtrace_device *device, psdtrace_setpoints *setpoints) {
  size_t j;
  psdtrace_device_poll(device);
  device->counters.periods++;
  memset(setpoints, 0, sizeof *setpoints);
  setpoints->joint_count = device->options.info.joint_count;
  device->in_period = 0;
  if (!device->session) return;
  if (device->fresh_command) {
    device->fresh_command = 0;
    device->missed_periods = 0;
    if (!(device->status & PSDTRACE_STATUS_FORCE_LIMIT_STOPPED) && !device->motors_enabled) {
      device->motors_enabled = 1;
      device->status = (uint8_t)((device->status & ~(PSDTRACE_STATUS_WATCHDOG_STOPPED | PSDTRACE_STATUS_HOST_STOPPED)) |
                                 PSDTRACE_STATUS_MOTORS_ENABLED);
    }
  } else {
    device->missed_periods++;
    if (device->motors_enabled && device->missed_periods >= device->options.watchdog_periods) {
      device->counters.watchdog_stops++;
      psdtrace_device_stop_motors(device, PSDTRACE_STATUS_WATCHDOG_STOPPED, PSDTRACE_STOP_WATCHDOG);
    }
  }
  device->in_period = 1;
  setpoints->in_session = 1;
  setpoints->motors_enabled = device->motors_enabled;
  setpoints->led_enable_mask = device->led_enable_mask;
  if (device->motors_enabled) {
    for (j = 0; j < PSDTRACE_DEVICE_MAX_JOINTS; ++j) setpoints->joint_velocity[j] = device->joint_velocity[j];
  }
}

int psdtrace_device_end_period(psdtrace_device *device, const psdtrace_telemetry *measured) {
  psdtrace_telemetry telemetry;
  int stopped = 0;
  uint8_t k;
  if (!device->in_period || measured == NULL) return 0;
  device->in_period = 0;
  if (!device->session) return 0; /* a stop arrived during the period: no more telemetry */
  device->counters.session_periods++;
  if (device->options.force_limit_enabled && !(device->status & PSDTRACE_STATUS_FORCE_LIMIT_STOPPED)) {
    for (k = 0; k < measured->force_channel_count && k < PSDTRACE_DEVICE_MAX_FORCE_CHANNELS; ++k) {
      int64_t value = measured->force_adc[k];
      if ((value < 0 ? -value : value) > (int64_t)device->options.force_limit_adc) {
        device->counters.force_limit_stops++;
        psdtrace_device_stop_motors(device, PSDTRACE_STATUS_FORCE_LIMIT_STOPPED, PSDTRACE_STOP_FORCE_LIMIT);
        stopped = 1;
        break;
      }
    }
  }
  telemetry = *measured;
  telemetry.status = device->status;
  device->last_telemetry_sequence = device->sequence;
  device->telemetry_sent = 1;
  device->answered = 0;
  send(device, PSDTRACE_TELEMETRY, &telemetry, 1);
  return stopped;
}

void psdtrace_device_step(psdtrace_device *device, const psdtrace_telemetry *measured, psdtrace_setpoints *setpoints) {
  psdtrace_device_end_period(device, measured);
  psdtrace_device_begin_period(device, setpoints);
}

int psdtrace_device_lockstep_ready(const psdtrace_device *device) {
  return device->session && (!device->telemetry_sent || device->answered);
}
