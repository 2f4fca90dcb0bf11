#include "page_ring.h"

#include <string.h>

#include "checksum.h"
#include "wire.h"

namespace ocs {

// A record takes as many consecutive pages as its header, bytes and CRC32 need (a
// slot); the ring is pages_ / span slots. The CRC32 at the end covers the header and
// the bytes across every page of the slot, so a write torn between two pages leaves
// a slot that does not check, and the one before it stands.
static size_t span_of(size_t n) {
  return (PageRing::kHeader + n + 4 + PageFlash::kPageBytes - 1) / PageFlash::kPageBytes;
}

// The bytes of a slot from `offset`, page by page.
static void slot_bytes(const PageFlash& flash, uint32_t first, size_t offset, uint8_t* out,
                       size_t n) {
  while (n > 0) {
    const uint32_t page = first + static_cast<uint32_t>(offset / PageFlash::kPageBytes);
    const size_t at = offset % PageFlash::kPageBytes;
    size_t take = PageFlash::kPageBytes - at;
    if (take > n) take = n;
    memcpy(out, flash.page(page) + at, take);
    out += take, offset += take, n -= take;
  }
}

bool PageRing::valid(uint32_t slot, size_t n, uint32_t& seq) const {
  const uint32_t first = slot * static_cast<uint32_t>(span_of(n));
  uint8_t header[kHeader];
  slot_bytes(flash_, first, 0, header, kHeader);
  uint32_t magic, len, crc;
  wire::get_u32(header, magic);
  wire::get_u32(header + 4, seq);
  wire::get_u32(header + 8, len);
  if (magic != kMagic || len != n) return false;
  uint32_t sum = crc32(header, kHeader);
  uint8_t chunk[64];
  for (size_t done = 0; done < n;) {
    const size_t take = n - done < sizeof chunk ? n - done : sizeof chunk;
    slot_bytes(flash_, first, kHeader + done, chunk, take);
    sum = crc32(chunk, take, sum);
    done += take;
  }
  uint8_t tail[4];
  slot_bytes(flash_, first, kHeader + n, tail, 4);
  wire::get_u32(tail, crc);
  return sum == crc;
}

void PageRing::scan(size_t n) {
  seq_ = 0, next_ = 0;
  const uint32_t slots = pages_ / static_cast<uint32_t>(span_of(n));
  for (uint32_t i = 0; i < slots; ++i) {
    uint32_t seq;
    // (A sequence number does not wrap: 2^32 writes is 400,000 times the flash's life.)
    if (valid(i, n, seq) && seq > seq_) seq_ = seq, next_ = (i + 1) % slots;
  }
  scanned_ = true;
}

bool PageRing::read(uint8_t* data, size_t n) {
  const uint32_t slots = pages_ / static_cast<uint32_t>(span_of(n));
  if (slots == 0) return false;
  scan(n);
  if (seq_ == 0) return false;
  const uint32_t newest = (next_ + slots - 1) % slots;
  slot_bytes(flash_, newest * static_cast<uint32_t>(span_of(n)), kHeader, data, n);
  return true;
}

bool PageRing::write(const uint8_t* data, size_t n) {
  const size_t span = span_of(n);
  const uint32_t slots = pages_ / static_cast<uint32_t>(span);
  if (slots == 0) return false;  // the ring is smaller than one record
  if (!scanned_) scan(n);
  uint8_t header[kHeader];
  wire::put_u32(header, kMagic);
  wire::put_u32(header + 4, seq_ + 1);
  wire::put_u32(header + 8, static_cast<uint32_t>(n));
  uint8_t tail[4];
  wire::put_u32(tail, crc32(data, n, crc32(header, kHeader)));
  // The slot's bytes: header | data | CRC32 | 0xFF to the end of its last page.
  const size_t total = kHeader + n + 4;
  const uint32_t first = next_ * static_cast<uint32_t>(span);
  for (size_t p = 0; p < span; ++p) {
    uint32_t words[PageFlash::kPageBytes / 4];
    uint8_t* page = reinterpret_cast<uint8_t*>(words);
    memset(page, 0xFF, sizeof words);
    for (size_t i = 0; i < PageFlash::kPageBytes; ++i) {
      const size_t at = p * PageFlash::kPageBytes + i;
      if (at >= total) break;
      page[i] = at < kHeader ? header[at] : at < kHeader + n ? data[at - kHeader]
                                                             : tail[at - kHeader - n];
    }
    if (!flash_.program(first + static_cast<uint32_t>(p), words)) return false;
  }
  uint32_t seq;
  // Read back: what the flash holds now is what counts.
  if (!valid(next_, n, seq) || seq != seq_ + 1) return false;
  seq_ = seq;
  next_ = (next_ + 1) % slots;
  return true;
}

}  // namespace ocs
