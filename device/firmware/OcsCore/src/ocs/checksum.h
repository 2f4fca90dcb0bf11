// CRC-16/CCITT-FALSE (frames) and CRC-32/ISO-HDLC (parameter blocks, zlib's crc32).
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace ocs {

// poly 0x1021, init 0xFFFF, no reflection, no final xor (Python: binascii.crc_hqx(d, 0xFFFF)).
uint16_t crc16_ccitt_false(const uint8_t* data, size_t n, uint16_t crc = 0xFFFF);

// poly 0x04C11DB7 reflected, init and final xor 0xFFFFFFFF (Python: zlib.crc32).
uint32_t crc32(const uint8_t* data, size_t n, uint32_t crc = 0);

}  // namespace ocs
