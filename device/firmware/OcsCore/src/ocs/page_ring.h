// A record kept in raw flash pages (the Due's SAM3X flash): each write goes whole
// to the next page of a ring, with a sequence number and a CRC32, so that a write
// torn by a power cut leaves the one before it, and the wear spreads over the
// ring. read() takes the newest page that checks. Portable: the board gives the
// pages (PageFlash); the tests give RAM.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "storage.h"

namespace ocs {

class PageFlash {
 public:
  static constexpr size_t kPageBytes = 256;  // the SAM3X's page
  virtual const uint8_t* page(uint32_t index) const = 0;
  // Erases page `index` and writes it; false if the controller refused.
  virtual bool program(uint32_t index, const uint32_t (&words)[kPageBytes / 4]) = 0;

 protected:
  ~PageFlash() = default;
};

class PageRing : public Storage {
 public:
  static constexpr uint32_t kMagic = 0x4C46434Fu;  // "OCFL"
  static constexpr size_t kHeader = 12;            // magic, sequence, length

  PageRing(PageFlash& flash, uint32_t pages) : flash_(flash), pages_(pages) {}
  bool read(uint8_t* data, size_t n) override;
  bool write(const uint8_t* data, size_t n) override;

 private:
  bool valid(uint32_t index, size_t n, uint32_t& seq) const;
  void scan(size_t n);

  PageFlash& flash_;
  uint32_t pages_;
  bool scanned_ = false;
  uint32_t seq_ = 0;   // the newest page's (0: none)
  uint32_t next_ = 0;  // the page written next
};

}  // namespace ocs
