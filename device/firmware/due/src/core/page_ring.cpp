// GENERATED copy of device/firmware/core/page_ring.cpp (python -m device.codegen): edit that.
#include "page_ring.h"

#include <string.h>

#include "checksum.h"
#include "wire.h"

namespace ocs {

bool PageRing::valid(uint32_t index, size_t n, uint32_t& seq) const {
  const uint8_t* page = flash_.page(index);
  uint32_t magic, len, crc;
  wire::get_u32(page, magic);
  wire::get_u32(page + 4, seq);
  wire::get_u32(page + 8, len);
  if (magic != kMagic || len != n || kHeader + n + 4 > PageFlash::kPageBytes) return false;
  wire::get_u32(page + kHeader + n, crc);
  return crc32(page, kHeader + n) == crc;
}

void PageRing::scan(size_t n) {
  seq_ = 0, next_ = 0;
  for (uint32_t i = 0; i < pages_; ++i) {
    uint32_t seq;
    // (A sequence number does not wrap: 2^32 writes is 400,000 times the flash's life.)
    if (valid(i, n, seq) && seq > seq_) seq_ = seq, next_ = (i + 1) % pages_;
  }
  scanned_ = true;
}

bool PageRing::read(uint8_t* data, size_t n) {
  scan(n);
  if (seq_ == 0) return false;
  memcpy(data, flash_.page((next_ + pages_ - 1) % pages_) + kHeader, n);
  return true;
}

bool PageRing::write(const uint8_t* data, size_t n) {
  if (kHeader + n + 4 > PageFlash::kPageBytes) return false;
  if (!scanned_) scan(n);
  uint32_t words[PageFlash::kPageBytes / 4];
  uint8_t* page = reinterpret_cast<uint8_t*>(words);
  memset(page, 0xFF, sizeof words);
  wire::put_u32(page, kMagic);
  wire::put_u32(page + 4, seq_ + 1);
  wire::put_u32(page + 8, static_cast<uint32_t>(n));
  memcpy(page + kHeader, data, n);
  wire::put_u32(page + kHeader + n, crc32(page, kHeader + n));
  uint32_t seq;
  // Read back: what the flash holds now is what counts.
  if (!flash_.program(next_, words) || !valid(next_, n, seq) || seq != seq_ + 1) return false;
  seq_ = seq;
  next_ = (next_ + 1) % pages_;
  return true;
}

}  // namespace ocs
