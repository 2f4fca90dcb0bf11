#include "storage.h"

#include "checksum.h"
#include "wire.h"

namespace ocs {

uint32_t block_crc32(const double* values) {
  uint32_t crc = 0;  // value by value: no 2 KB block on the stack
  for (int i = 0; i < proto::kParamCount; ++i) {
    uint8_t bytes[8];
    wire::put_f64(bytes, values[i]);
    crc = crc32(bytes, sizeof bytes, crc);
  }
  return crc;
}

void StoredRecord::encode(uint8_t (&out)[kStoredRecordSize]) const {
  uint8_t* p = out;
  wire::put_u32(p, kStoredMagic), p += 4;
  wire::put_u32(p, proto::kTableCrc32), p += 4;
  wire::put_u32(p, boots), p += 4;
  *p++ = configured ? 1 : discarded ? 2 : 0;
  wire::put_u32(p, activations), p += 4;
  for (int i = 0; i < proto::kParamCount; ++i) wire::put_f64(p, values[i]), p += 8;
  wire::put_u32(p, crc32(out, kStoredRecordSize - 4));
}

bool StoredRecord::decode(const uint8_t (&in)[kStoredRecordSize]) {
  uint32_t magic, table, crc;
  wire::get_u32(in + kStoredRecordSize - 4, crc);
  if (crc32(in, kStoredRecordSize - 4) != crc) return false;  // torn or corrupt
  const uint8_t* p = in;
  wire::get_u32(p, magic), p += 4;
  wire::get_u32(p, table), p += 4;
  const bool now = magic == kStoredMagic && table == proto::kTableCrc32;
  const bool earlier = magic == kEarlierStoredMagic && table == proto::kEarlierTableCrc32;
  if (!now && !earlier) return false;  // another table
  wire::get_u32(p, boots), p += 4;
  configured = *p == 1;
  discarded = *p++ == 2;
  uint32_t field;
  wire::get_u32(p, field), p += 4;
  for (int i = 0; i < proto::kParamCount; ++i) wire::get_f64(p, values[i]), p += 8;
  if (earlier) {
    // Its field is the values' CRC32: checked here, as the boot checks a set.
    if (configured && field != block_crc32(values)) return false;
    activations = configured ? 1 : 0;
  } else {
    activations = field;
  }
  return true;
}

}  // namespace ocs
