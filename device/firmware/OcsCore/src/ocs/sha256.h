// SHA-256 and HMAC-SHA256 (FIPS 180-4, RFC 2104) for the pairing: no heap, one
// context on the stack. Python's hashlib/hmac are the reference (tests/device).
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace ocs {

class Sha256 {
 public:
  static constexpr size_t kDigest = 32;
  static constexpr size_t kBlock = 64;

  Sha256();
  void update(const uint8_t* data, size_t n);
  void finish(uint8_t (&digest)[kDigest]);

 private:
  void compress(const uint8_t* block);
  uint32_t h_[8];
  uint8_t buf_[kBlock];
  size_t len_ = 0;      // bytes in buf_
  uint64_t total_ = 0;  // bytes hashed
};

// HMAC-SHA256 of the concatenation of `parts` under `key` (any length, RFC 2104).
struct Bytes {
  const uint8_t* data;
  size_t n;
};
void hmac_sha256(const uint8_t* key, size_t key_len, const Bytes* parts, size_t count,
                 uint8_t (&mac)[Sha256::kDigest]);

// Equal without an early exit: the time taken says nothing of where they differ.
bool equal_ct(const uint8_t* a, const uint8_t* b, size_t n);

}  // namespace ocs
