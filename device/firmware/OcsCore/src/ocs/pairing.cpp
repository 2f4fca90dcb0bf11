#include "pairing.h"

#include <string.h>

#include "checksum.h"
#include "sha256.h"
#include "wire.h"

namespace ocs {

namespace m = proto::model;

// strnlen, which newlib hides in strict C++.
static size_t bounded_len(const char* s, size_t field) {
  size_t n = 0;
  while (n < field && s[n] != 0) ++n;
  return n;
}

void PairingRecord::encode(uint8_t (&out)[kPairingRecordSize]) const {
  memset(out, 0, sizeof out);
  uint8_t* p = out;
  wire::put_u32(p, kPairingMagic), p += 4;
  *p++ = paired ? 1 : 0;
  memcpy(p, key, m::kKeyBytes), p += m::kKeyBytes;
  *p++ = wifi_set ? 1 : 0;
  memcpy(p, ssid, bounded_len(ssid, m::kSsidMax)), p += m::kSsidMax;
  memcpy(p, password, bounded_len(password, m::kPasswordMax)), p += m::kPasswordMax;
  wire::put_u32(p, crc32(out, kPairingRecordSize - 4));
}

bool PairingRecord::decode(const uint8_t (&in)[kPairingRecordSize]) {
  uint32_t magic, crc;
  wire::get_u32(in + kPairingRecordSize - 4, crc);
  wire::get_u32(in, magic);
  if (crc32(in, kPairingRecordSize - 4) != crc || magic != kPairingMagic) return false;
  const uint8_t* p = in + 4;
  paired = *p++ != 0;
  memcpy(key, p, m::kKeyBytes), p += m::kKeyBytes;
  wifi_set = *p++ != 0;
  memset(ssid, 0, sizeof ssid);
  memset(password, 0, sizeof password);
  memcpy(ssid, p, m::kSsidMax), p += m::kSsidMax;
  memcpy(password, p, m::kPasswordMax);
  // Access point settings that break a rule are not used: no access point (the key is).
  if (wifi_set && !(valid_ssid(ssid, m::kSsidMax) && valid_password(password, m::kPasswordMax))) {
    wifi_set = false;
  }
  return true;
}

uint32_t key_id_of(const uint8_t (&key)[m::kKeyBytes]) {
  Sha256 h;
  h.update(proto::model::kKeyIdDomain, sizeof proto::model::kKeyIdDomain);
  h.update(key, m::kKeyBytes);
  uint8_t digest[Sha256::kDigest];
  h.finish(digest);
  uint32_t id;
  wire::get_u32(digest, id);
  return id != 0 ? id : 1;
}

uint32_t PairingRecord::key_id() const { return paired ? key_id_of(key) : 0; }

bool valid_ssid(const char* ssid, size_t field) {
  const size_t n = bounded_len(ssid, field);
  return n >= 1 && n <= m::kSsidMax;
}

bool valid_password(const char* password, size_t field) {
  const size_t n = bounded_len(password, field);
  if (n < m::kPasswordMin || n > m::kPasswordMax) return false;
  for (size_t i = 0; i < n; ++i) {
    if (password[i] < 0x20 || password[i] > 0x7E) return false;
  }
  for (size_t i = n; i < field; ++i) {
    if (password[i] != 0) return false;  // text after the end: not what the host meant
  }
  return true;
}

}  // namespace ocs
