// The device: frame parser, parameter store (staged / active), RM streaming.
// Portable core: no heap, no exceptions, no RTTI; the board glue feeds bytes in,
// calls poll() with its clock, and provides a Sink for the bytes out.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "cobs.h"
#include "protocol_generated.h"
#include "reference_model.h"

namespace ocs {

class Sink {
 public:
  // Writes a whole encoded frame; false if the link is gone (the frame is lost).
  virtual bool write(const uint8_t* data, size_t n) = 0;

 protected:
  ~Sink() = default;
};

class Device {
 public:
  static constexpr size_t kMaxFrame = proto::kFrameOverhead + proto::kMaxBody;
  static constexpr size_t kMaxEncoded = cobs::max_encoded(kMaxFrame);
  static constexpr int kFastBurst = 16;  // samples per poll() in FAST mode

  Device(const char* firmware_version, const char* board, Sink& sink);

  // Bytes from the link, in any chunking; complete frames are handled at once.
  void feed(const uint8_t* data, size_t n, uint64_t now_us);
  // Emits the samples that are due (PACED) or a burst of them (FAST).
  void poll(uint64_t now_us);
  // A new client connected (or the link was reset): drop any partial frame, stop streaming.
  void reset_link();

  bool streaming() const { return streaming_; }
  bool configured() const { return configured_; }
  uint32_t active_crc32() const { return active_crc32_; }
  // Microseconds until the next paced sample is due (for the glue's sleep), or -1.
  int64_t next_due_us(uint64_t now_us) const;

 private:
  void handle_frame(const uint8_t* frame, size_t n, uint64_t now_us);
  void send(proto::MsgType type, uint16_t request_id, const uint8_t* body, size_t n);
  template <class M>
  void reply(uint16_t request_id, const M& msg) {
    uint8_t body[M::kSize > 0 ? M::kSize : 1];
    msg.encode(body);
    send(M::kType, request_id, body, M::kSize);
  }
  void nak(uint16_t request_id, proto::Nak reason, uint8_t rejected_type);
  void emit_sample();
  void finish_stream();
  uint32_t staged_crc32() const;
  RmParams active_rm() const;

  Sink& sink_;
  char firmware_version_[16] = {};
  char board_[16] = {};

  double staged_[proto::kParamCount];
  double active_[proto::kParamCount];
  bool configured_ = false;
  uint32_t active_crc32_ = 0;

  uint8_t rx_[kMaxEncoded];
  size_t rx_len_ = 0;
  bool rx_overflow_ = false;

  ReferenceModel rm_;
  bool streaming_ = false;
  proto::StartMode mode_ = proto::StartMode::kPaced;
  uint16_t stream_request_ = 0;
  uint32_t seq_ = 0;
  uint64_t stream_start_us_ = 0;
  uint64_t period_us_ = 0;
};

}  // namespace ocs
