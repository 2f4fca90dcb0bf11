// The pairing: the key a network link's COMMIT and START must be signed with, and
// the access point's name and password. Set over the USB serial link only (PAIR,
// WIFI), kept in its own record beside the committed set (NVS on the ESP32, a file
// on the host build), never in the source. A record that does not check is ignored:
// the unit is then unpaired and says so (STATUS).
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "protocol_generated.h"

namespace ocs {

// magic, paired, key, wifi set, ssid, password, record CRC32
constexpr size_t kPairingRecordSize =
    4 + 1 + proto::model::kKeyBytes + 1 + proto::model::kSsidMax + proto::model::kPasswordMax + 4;
constexpr uint32_t kPairingMagic = 0x5050434Fu;  // "OCPP"

struct PairingRecord {
  bool paired = false;
  uint8_t key[proto::model::kKeyBytes] = {};
  bool wifi_set = false;
  char ssid[proto::model::kSsidMax + 1] = {};          // NUL-terminated
  char password[proto::model::kPasswordMax + 1] = {};  // NUL-terminated

  void encode(uint8_t (&out)[kPairingRecordSize]) const;
  bool decode(const uint8_t (&in)[kPairingRecordSize]);  // false: it does not check
  uint32_t key_id() const;  // 0 when unpaired
};

// What identifies a key without showing it (spec.key_id): never 0.
uint32_t key_id_of(const uint8_t (&key)[proto::model::kKeyBytes]);

// WIFI's rules: an SSID of 1-32 bytes; a WPA2 passphrase of 8-63 printable ASCII.
bool valid_ssid(const char* ssid, size_t field);
bool valid_password(const char* password, size_t field);

}  // namespace ocs
