// GENERATED copy of device/firmware/core/storage.cpp (python -m device.codegen): edit that.
#include "storage.h"

#include "checksum.h"
#include "wire.h"

namespace ocs {

void StoredRecord::encode(uint8_t (&out)[kStoredRecordSize]) const {
  uint8_t* p = out;
  wire::put_u32(p, kStoredMagic), p += 4;
  wire::put_u32(p, proto::kTableCrc32), p += 4;
  wire::put_u32(p, boots), p += 4;
  *p++ = configured ? 1 : 0;
  wire::put_u32(p, active_crc32), p += 4;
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
  if (magic != kStoredMagic || table != proto::kTableCrc32) return false;  // another table
  wire::get_u32(p, boots), p += 4;
  configured = *p++ != 0;
  wire::get_u32(p, active_crc32), p += 4;
  for (int i = 0; i < proto::kParamCount; ++i) wire::get_f64(p, values[i]), p += 8;
  return true;
}

}  // namespace ocs
