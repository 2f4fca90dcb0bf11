// libFuzzer harness for the firmware's byte parser and request handlers.
//
// Property checked on every input, beyond "no crash, no hang, no sanitizer report":
// the device answers exactly the frames whose COBS, length and CRC-16 are valid,
// one reply each; a frame with a bad CRC is never acted on.
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "../core/checksum.h"
#include "../core/cobs.h"
#include "../core/device.h"

namespace {

class CountingSink : public ocs::Sink {
 public:
  size_t replies = 0;
  bool write(const uint8_t* data, size_t n) override {
    // Every frame the device sends must itself be valid.
    if (n < 2 || data[n - 1] != 0) abort();
    uint8_t frame[ocs::Device::kMaxFrame];
    const size_t len = ocs::cobs::decode(data, n - 1, frame, sizeof frame);
    if (len < ocs::proto::kFrameOverhead) abort();
    uint16_t crc;
    ocs::wire::get_u16(frame + len - 2, crc);
    if (ocs::crc16_ccitt_false(frame, len - 2) != crc) abort();
    if (frame[1] != static_cast<uint8_t>(ocs::proto::MsgType::kSample)) ++replies;
    return true;
  }
};

// How many frames in the input a correct device must answer.
size_t valid_frames(const uint8_t* data, size_t size) {
  size_t count = 0, start = 0;
  for (size_t i = 0; i < size; ++i) {
    if (data[i] != 0) continue;
    const size_t n = i - start;
    if (n > 0 && n <= ocs::Device::kMaxEncoded) {
      uint8_t frame[ocs::Device::kMaxFrame];
      const size_t len = ocs::cobs::decode(data + start, n, frame, sizeof frame);
      if (len >= ocs::proto::kFrameOverhead) {
        uint16_t crc;
        ocs::wire::get_u16(frame + len - 2, crc);
        if (ocs::crc16_ccitt_false(frame, len - 2) == crc) ++count;
      }
    }
    start = i + 1;
  }
  return count;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  CountingSink sink;
  ocs::Device device("fuzz", "fuzz", sink);
  // Feed in two uneven chunks: the parser must not care where reads split.
  const size_t cut = size ? data[0] % (size + 1) : 0;
  device.feed(data, cut, 0);
  device.feed(data + cut, size - cut, 1000);
  if (sink.replies != valid_frames(data, size)) abort();
  device.poll(2000);  // a started stream advances without trouble
  return 0;
}
