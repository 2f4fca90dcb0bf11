// The device: frame parser, parameter store (staged / active), RM streaming,
// sessions. Portable core: no heap, no exceptions, no RTTI; the board glue feeds
// bytes in, calls poll() with its clock, and provides a Sink for the bytes out.
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "analog.h"
#include "cobs.h"
#include "pairing.h"
#include "protocol_generated.h"
#include "reference_model.h"
#include "sha256.h"
#include "storage.h"

namespace ocs {

class Sink {
 public:
  // Writes a whole encoded frame within the glue's bounded wait
  // (proto::model::kWriteTimeoutS); false if it could not (the frame is lost, or
  // cut: the glue then starts its next write with a 0x00 so the host resyncs).
  virtual bool write(const uint8_t* data, size_t n) = 0;

 protected:
  ~Sink() = default;
};

// The receive side of a frame-at-0x00 link: bytes in any chunking, whole frames out.
struct FrameBuffer {
  static constexpr size_t kMaxFrame = proto::kFrameOverhead + proto::kMaxBody;
  static constexpr size_t kMaxEncoded = cobs::max_encoded(kMaxFrame);
  uint8_t bytes[kMaxEncoded];
  size_t len = 0;
  bool overflow = false;  // longer than any valid frame: dropped at the delimiter
  void clear() { len = 0; overflow = false; }
};

// What the link the device serves is: the USB serial link is physical access
// (PAIR and WIFI taken there, COMMIT and START unsigned); on a network link a paired
// unit takes COMMIT and START only signed with the key.
enum class LinkKind : uint8_t { kUsb, kNetwork };

// The board's random bytes for the session nonces (a hardware RNG where there is one).
using Entropy = void (*)(uint8_t* out, size_t n);

class Device {
 public:
  static constexpr size_t kMaxFrame = FrameBuffer::kMaxFrame;
  static constexpr size_t kMaxEncoded = FrameBuffer::kMaxEncoded;
  static constexpr int kBurst = 16;  // samples (FAST) or check steps per poll()

  Device(const char* firmware_version, const char* board, Sink& sink);

  // Bytes from the link, in any chunking; complete frames are handled at once.
  void feed(const uint8_t* data, size_t n, uint64_t now_us);
  // Emits the samples that are due (PACED) or a burst of them (FAST); advances
  // a COMMIT's check flight.
  void poll(uint64_t now_us);
  // At boot, before any byte: load the committed set the storage holds (checked
  // whole, else discarded), and count this boot. Without it the unit keeps nothing.
  void boot_from(Storage& storage);
  // At boot: the pairing record (key, access point) from its own storage. Without it
  // the unit is unpaired and PAIR / WIFI answer no_storage. False: something is
  // stored that is not a record (the unit is then unpaired; a board with WiFi
  // starts no access point, the host build refuses to start).
  bool pairing_from(Storage& storage);
  void set_link(LinkKind kind) { link_ = kind; }
  void set_entropy(Entropy entropy) { entropy_ = entropy; }
  // The board's DAC: each sample's code is put there too (it holds the last one).
  void set_analog(AnalogOut* out) { analog_ = out; }
  // The link's session ended or a new one began at the transport (a TCP client
  // came or went): drop any partial frame, stop any stream or check.
  void reset_link();
  // Bytes from a second connection while one holds the unit (TCP builds), through
  // its own `rx`: reads (HELLO, STATUS) are answered on `out`, every other valid
  // request NAK busy. Returns the number refused; `answered` counts every reply.
  int serve_guest(FrameBuffer& rx, const uint8_t* data, size_t n, Sink& out, int& answered);
  // Bytes from the USB serial link of a board whose unit is served on the network
  // (the ESP32): HELLO, STATUS, PAIR and WIFI answered on `out`, the rest NAK busy.
  void serve_setup(FrameBuffer& rx, const uint8_t* data, size_t n, Sink& out);

  bool streaming() const { return streaming_; }
  bool checking() const { return checking_; }
  bool busy() const { return streaming_ || checking_; }
  bool configured() const { return configured_; }
  uint32_t active_crc32() const { return active_crc32_; }
  uint32_t activations() const { return activations_; }
  // Microseconds until poll() has work (a paced sample due), 0 now, -1 none.
  int64_t next_due_us(uint64_t now_us) const;
  const PairingRecord& pairing() const { return pairing_; }
  // Counts PAIR and WIFI changes: the glue restarts its access point when it moves.
  uint32_t pairing_changes() const { return pairing_changes_; }

 private:
  void handle_frame(const uint8_t* frame, size_t n, uint64_t now_us);
  void handle_commit(uint16_t req, const uint8_t* body, size_t len, uint64_t now_us);
  void handle_session(uint16_t req, const uint8_t* body, size_t len, uint64_t now_us);
  // Signs a reply's encoded body in place (its last kMacBytes) when paired: over the
  // host's nonce, the unit's, the type, the request id, the body and `extra`.
  void seal(uint8_t* body, size_t size, uint8_t type, uint16_t req, const uint8_t* host_nonce,
            const uint8_t* unit_nonce, const uint8_t* extra = nullptr, size_t extra_len = 0);
  template <class M>
  void reply_sealed(Sink& out, uint16_t req, const M& msg, const uint8_t* host_nonce,
                    const uint8_t* unit_nonce, const uint8_t* extra = nullptr,
                    size_t extra_len = 0) {
    uint8_t body[M::kSize];
    msg.encode(body);
    memset(body + M::kSize - proto::model::kMacBytes, 0, proto::model::kMacBytes);
    seal(body, M::kSize, static_cast<uint8_t>(M::kType), req, host_nonce, unit_nonce, extra,
         extra_len);
    send(out, M::kType, req, body, M::kSize);
  }
  template <class M>
  void reply_in_session(uint16_t req, const M& msg, const uint8_t* extra = nullptr,
                        size_t extra_len = 0) {
    reply_sealed(sink_, req, msg, host_nonce_, nonce_, extra, extra_len);
  }
  // A side request (a guest's or the setup link's) answered on `out`; false: refused.
  bool answer_side(const uint8_t* frame, size_t len, uint8_t type, uint16_t req, Sink& out,
                   bool setup);
  void answer_pair(Sink& out, uint16_t req, const uint8_t* body, size_t len);
  void answer_wifi(Sink& out, uint16_t req, const uint8_t* body, size_t len);
  proto::PairStatus keep_pairing(const PairingRecord& next);
  // A COMMIT or START from a network link to a paired unit: signed with this
  // session's nonce and a counter above the last one taken.
  // A COMMIT's MAC covers the staged block too (`extra`): a CRC32 can be forged.
  bool authentic(uint8_t type, const uint8_t* body, size_t len, uint32_t counter,
                 const uint8_t* extra = nullptr, size_t extra_len = 0);
  void answer_hello(Sink& out, uint16_t req);
  void answer_status(Sink& out, uint16_t req, const uint8_t* body, size_t len);
  void send(Sink& sink, proto::MsgType type, uint16_t request_id, const uint8_t* body, size_t n);
  template <class M>
  void reply_to(Sink& out, uint16_t request_id, const M& msg) {
    uint8_t body[M::kSize > 0 ? M::kSize : 1];
    msg.encode(body);
    send(out, M::kType, request_id, body, M::kSize);
  }
  template <class M>
  void reply(uint16_t request_id, const M& msg) {
    reply_to(sink_, request_id, msg);
  }
  void nak(uint16_t request_id, proto::Nak reason, uint8_t rejected_type);
  void emit_sample();
  void finish_stream(ReferenceModel::Outcome outcome);
  void advance_check(uint64_t now_us);
  void finish_check(ReferenceModel::Outcome outcome);
  void stop_all();
  void store();
  uint32_t staged_crc32() const;

  Sink& sink_;
  char firmware_version_[16] = {};
  char board_[16] = {};

  double staged_[proto::kParamCount];
  double active_[proto::kParamCount];
  // The stored record and a block's bytes (each about 2 KB with the curve tables):
  // here, not on the stack, whose 8 KB on an ESP32's loop task they would crowd.
  StoredRecord record_;
  uint8_t scratch_[kStoredRecordSize];
  bool configured_ = false;
  uint32_t active_crc32_ = 0;  // the active block's: shown, never compared as its proof
  uint32_t activations_ = 0;  // sets made active since the first boot (stored)
  bool discarded_ = false;  // a stored record was discarded; nothing committed since

  FrameBuffer rx_;

  ReferenceModel rm_;  // the stream's flight, or a COMMIT's check flight
  bool streaming_ = false;
  proto::StartMode mode_ = proto::StartMode::kPaced;
  uint16_t stream_request_ = 0;
  uint32_t seq_ = 0;
  uint64_t stream_start_us_ = 0;
  uint64_t period_us_ = 0;

  bool checking_ = false;  // a COMMIT flies the staged set before it becomes active
  uint16_t check_request_ = 0;
  uint32_t check_crc32_ = 0;
  uint64_t check_progress_us_ = 0;
  // The last block whose check flight failed, by its SHA-256 (a CRC32 is forged by
  // four chosen bytes: a set is known by its bytes, or by a digest no one can aim at).
  bool refused_valid_ = false;
  uint8_t refused_digest_[Sha256::kDigest] = {};
  uint8_t refused_status_ = 0;

  uint32_t sessions_ = 0;
  uint32_t streams_dropped_ = 0;
  uint32_t frames_lost_ = 0;
  uint32_t flights_failed_ = 0;
  uint32_t busy_refused_ = 0;

  LinkKind link_ = LinkKind::kUsb;
  AnalogOut* analog_ = nullptr;
  Entropy entropy_ = nullptr;
  Storage* pairing_storage_ = nullptr;
  PairingRecord pairing_;
  uint32_t pairing_changes_ = 0;
  uint8_t nonce_[proto::model::kNonceBytes] = {};
  uint8_t host_nonce_[proto::model::kNonceBytes] = {};  // the session's SESSION gave it
  Sha256 stream_hash_;  // of this stream's SAMPLE bodies: END's signature covers it
  bool nonce_valid_ = false;  // a SESSION on this link gave one
  uint32_t last_counter_ = 0;
  uint32_t auth_refused_ = 0;

  Storage* storage_ = nullptr;
  uint32_t boots_ = 0;
  proto::StorageState storage_state_ = proto::StorageState::kNone;

  friend struct DeviceTest;  // the guard tests (firmware/tests) stage what no host may
};

}  // namespace ocs
