// The committed set kept across resets and power cycles: one record, written on
// every successful COMMIT and (its boot counter) at every boot, read at boot. A
// record whose magic, parameter table, values or CRC32 do not check is discarded,
// never half-loaded: the unit then boots unconfigured and says so in STATUS.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "protocol_generated.h"

namespace ocs {

// Where the record lives: a file (host build), a semihosting file (QEMU), the
// board's flash or NVS (Due, ESP32). Whole records only.
class Storage {
 public:
  // false: nothing stored. Something that is not a whole record reads as zeros.
  virtual bool read(uint8_t* data, size_t n) = 0;
  virtual bool write(const uint8_t* data, size_t n) = 0;

 protected:
  ~Storage() = default;
};

// magic, table CRC32, boots, configured, activations, the values, record CRC32.
// The earlier layout ("OCSS", the earlier table) had the values' CRC32 where the
// activations are: it is read (the values are the same parameters), never written.
constexpr size_t kStoredRecordSize = 4 + 4 + 4 + 1 + 4 + 8 * proto::kParamCount + 4;
constexpr uint32_t kStoredMagic = 0x3553434Fu;  // "OCS5"
constexpr uint32_t kEarlierStoredMagic = 0x5353434Fu;  // "OCSS"

// A parameter block's CRC32 (its values in index order, little-endian doubles): the
// summary shown to people, never the proof that two sets are the same.
uint32_t block_crc32(const double* values);

struct StoredRecord {
  uint32_t boots = 0;
  bool configured = false;
  // Not configured because a record was discarded, and no set committed since: the
  // unit says "discarded" at every boot until then, not only at the first. (Stored
  // in the configured byte: 0 empty, 1 configured, 2 discarded.)
  bool discarded = false;
  // Sets made active since the first boot: 1 for a set the earlier layout held.
  uint32_t activations = 0;
  double values[proto::kParamCount] = {};

  void encode(uint8_t (&out)[kStoredRecordSize]) const;
  // False when anything does not check (magic, table, record CRC32).
  bool decode(const uint8_t (&in)[kStoredRecordSize]);
};

}  // namespace ocs
