// libFuzzer harness for the firmware's byte parser and request handlers.
//
// Property checked on every input, beyond "no crash, no hang, no sanitizer report":
// the device answers exactly the frames whose COBS, length and CRC-16 are valid,
// one reply each; a frame with a bad CRC is never acted on. The oracle decodes
// COBS and computes the CRC with its own code, written from the definitions (a
// byte-at-a-time COBS walk, a bit-at-a-time CRC), so that it does not share a bug
// with the firmware's.
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "ocs/device.h"

namespace {

// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor.
uint16_t oracle_crc16(const uint8_t* data, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    for (int bit = 7; bit >= 0; --bit) {
      const bool in = (data[i] >> bit) & 1;
      const bool top = crc & 0x8000;
      crc = static_cast<uint16_t>(crc << 1);
      if (in != top) crc ^= 0x1021;
    }
  }
  return crc;
}

// COBS: a code byte k is followed by k - 1 data bytes, then a zero unless k is 0xFF
// or the block ends the input. Returns the decoded length, or 0 if not valid COBS
// or longer than `cap`.
size_t oracle_cobs(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  size_t i = 0, o = 0;
  while (i < n) {
    const uint8_t code = in[i++];
    if (code == 0) return 0;
    for (uint8_t k = 1; k < code; ++k) {
      if (i >= n || in[i] == 0 || o >= cap) return 0;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < n) {
      if (o >= cap) return 0;
      out[o++] = 0;
    }
  }
  return o;
}

// A decoded frame is valid: long enough, and its last two bytes (little-endian)
// are the CRC of the rest.
bool oracle_valid(const uint8_t* frame, size_t len) {
  if (len < ocs::proto::kFrameOverhead) return false;
  const uint16_t crc = static_cast<uint16_t>(frame[len - 2] | (frame[len - 1] << 8));
  return oracle_crc16(frame, len - 2) == crc;
}

class CountingSink : public ocs::Sink {
 public:
  size_t replies = 0;
  bool refuse = false;  // a link that takes nothing: every write fails (and is counted)
  bool write(const uint8_t* data, size_t n) override {
    // Every frame the device sends must itself be valid.
    if (n < 2 || data[n - 1] != 0) abort();
    uint8_t frame[ocs::Device::kMaxFrame];
    const size_t len = oracle_cobs(data, n - 1, frame, sizeof frame);
    if (!oracle_valid(frame, len)) abort();
    if (frame[1] != static_cast<uint8_t>(ocs::proto::MsgType::kSample)) ++replies;
    return !refuse;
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
      const size_t len = oracle_cobs(data + start, n, frame, sizeof frame);
      if (oracle_valid(frame, len)) ++count;
    }
    start = i + 1;
  }
  return count;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  CountingSink sink;
  sink.refuse = size > 1 && (data[1] & 0x80);  // half the inputs: a link that stalls
  ocs::Device device("fuzz", "fuzz", sink);
  // Feed in two uneven chunks: the parser must not care where reads split.
  const size_t cut = size ? data[0] % (size + 1) : 0;
  device.feed(data, cut, 0);
  device.feed(data + cut, size - cut, 1000);
  const size_t valid = valid_frames(data, size);
  if (sink.replies != valid) abort();
  device.poll(2000);  // a started stream advances (or is dropped) without trouble
  device.poll(3000);
  if (sink.refuse && device.streaming()) abort();  // a stalled link never keeps a stream

  // The same bytes from a guest connection: every valid frame answered once (a read
  // or NAK busy), nothing else; the device's own state untouched by them.
  CountingSink guest_sink;
  ocs::FrameBuffer guest_rx;
  int answered = 0;
  const bool configured = device.configured();
  const uint32_t active = device.active_crc32();
  device.serve_guest(guest_rx, data, size, guest_sink, answered);
  if (static_cast<size_t>(answered) != valid || guest_sink.replies != valid) abort();
  if (device.configured() != configured || device.active_crc32() != active) abort();
  return 0;
}
