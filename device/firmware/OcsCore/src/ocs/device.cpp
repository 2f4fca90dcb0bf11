#include "device.h"

#include <float.h>
#include <string.h>

#include "checksum.h"
#include "detmath.h"
#include "sha256.h"

namespace ocs {

using proto::MsgType;

static void copy16(char (&dst)[16], const char* src) {
  size_t i = 0;
  for (; i < 15 && src[i]; ++i) dst[i] = src[i];
  for (; i < 16; ++i) dst[i] = 0;
}

// A curve's rows, as sim.motor checks a curve: `points` rows of strictly
// increasing first column (the first at `first` when it is >= 0), every row past
// them 0 in every column (one block for one curve).
static bool curve_valid(const double* p, int count_index, int first_column, int second_column,
                        double first) {
  const double count = p[count_index];  // (an integer within its bounds: checked before,
  if (!(count >= 1.0 && count <= proto::kCurvePoints)) return false;  // and again here)
  const int n = static_cast<int>(count);
  const double* x = p + first_column;
  const double* y = p + second_column;
  if (first >= 0.0 && x[0] != first) return false;
  for (int i = 1; i < n; ++i) {
    if (!(x[i] > x[i - 1])) return false;
  }
  for (int i = n; i < proto::kCurvePoints; ++i) {
    if (x[i] != 0.0 || y[i] != 0.0) return false;
  }
  return true;
}

// The motor's total impulse: the trapezoids of the thrust curve.
static double impulse_of(const double* p) {  // (after curve_valid: the count is in range)
  const int n = static_cast<int>(p[proto::kThrustPoints]);
  const double* t = p + proto::kThrustTimeS;
  const double* f = p + proto::kThrustN;
  double impulse = 0.0;
  for (int i = 0; i + 1 < n; ++i) impulse += (t[i + 1] - t[i]) * (f[i] + f[i + 1]) / 2;
  return impulse;
}

// The set's cross-field rules, as sim.bounds.vehicle_problem, sim.motor and
// sim.weather state them: the curves well formed (the wind profile's too), the
// ground pressure one the site's altitude can have, propellant lighter than the
// rocket and at most a fraction of it, a motor with an impulse, and an ideal speed
// gain (the rocket equation) an unguided rocket can have, so every committed set's
// reference flight comes back down.
static bool set_can_fly(const double* p) {
  using namespace proto;
  if (!curve_valid(p, kThrustPoints, kThrustTimeS, kThrustN, 0.0)) return false;
  if (!curve_valid(p, kDragPoints, kDragMach, kDragCd, -1.0)) return false;
  if (!curve_valid(p, kWindPoints, kWindAltitudeM, kWindMps, -1.0)) return false;
  const double ratio = p[kGroundPressureHpa] / isa_pressure_hpa(p[kSiteAltitudeM]);
  if (!(ratio >= model::kGroundPressureRatioLow && ratio <= model::kGroundPressureRatioHigh)) {
    return false;
  }
  const double m0 = p[kMassKg], mp = p[kFuelMassKg];
  if (!(mp < m0) || mp > model::kMaxPropellantFraction * m0) return false;
  const double impulse = impulse_of(p);
  if (!(impulse > 0.0)) return false;
  const double dv = mp <= 0 ? impulse / m0 : impulse / mp * detmath::log(m0 / (m0 - mp));
  return dv <= model::kMaxIdealDeltaVMps;
}

Device::Device(const char* firmware_version, const char* board, Sink& sink) : sink_(sink) {
  copy16(firmware_version_, firmware_version);
  copy16(board_, board);
  for (int i = 0; i < proto::kParamCount; ++i) staged_[i] = active_[i] = proto::kParams[i].default_value;
}

// Finite and not subnormal (0 is normal): a subnormal costs soft-float dearly and
// no physical quantity here is one.
static bool normal(double v) {
  if (!(v == v) || v - v != 0.0) return false;  // NaN or infinite
  return v == 0.0 || v >= DBL_MIN || v <= -DBL_MIN;
}

static bool all_normal(const double* values) {
  for (int i = 0; i < proto::kParamCount; ++i) {
    if (!normal(values[i])) return false;
  }
  return true;
}

static bool accepts(const proto::ParamDef& d, double v) {
  const bool low = d.min_inclusive ? v >= d.minimum : v > d.minimum;
  const bool high = d.max_inclusive ? v <= d.maximum : v < d.maximum;
  if (!(low && high)) return false;
  // A code takes whole numbers only (within its bounds, so the cast is defined).
  return !d.integer || static_cast<double>(static_cast<int64_t>(v)) == v;
}

// A parameter block's bytes: the values in index order, little-endian doubles.
static void block_bytes(const double* values, uint8_t (&block)[8 * proto::kParamCount]) {
  for (int i = 0; i < proto::kParamCount; ++i) wire::put_f64(block + 8 * i, values[i]);
}

static void digest_of(const uint8_t* block, size_t n, uint8_t (&out)[Sha256::kDigest]) {
  Sha256 h;
  h.update(block, n);
  h.finish(out);
}

// True if `block`'s SHA-256 is `digest`: computed only where a refusal is remembered.
static bool digest_is(const uint8_t* block, size_t n, const uint8_t (&digest)[Sha256::kDigest]) {
  uint8_t d[Sha256::kDigest];
  digest_of(block, n, d);
  return equal_ct(d, digest, sizeof d);
}

void Device::boot_from(Storage& storage) {
  storage_ = &storage;
  uint8_t (&bytes)[kStoredRecordSize] = scratch_;
  StoredRecord& record = record_;
  const bool found = storage.read(bytes, sizeof bytes);
  const bool valid = found && record.decode(bytes);
  storage_state_ = found && !valid ? proto::StorageState::kDiscarded : proto::StorageState::kEmpty;
  if (valid && record.configured) {
    // Loaded only if it is a set COMMIT would take: its block CRC, normal values,
    // each within its bounds (so the curves' counts are), then the vehicle rules.
    // (Its flight was checked when it was committed.)
    bool ok = all_normal(record.values);
    for (int i = 0; ok && i < proto::kParamCount; ++i) ok = accepts(proto::kParams[i], record.values[i]);
    ok = ok && set_can_fly(record.values);
    if (ok) {
      memcpy(active_, record.values, sizeof active_);
      memcpy(staged_, record.values, sizeof staged_);
      active_crc32_ = block_crc32(record.values);
      configured_ = true;
      storage_state_ = proto::StorageState::kLoaded;
    } else {
      storage_state_ = proto::StorageState::kDiscarded;
    }
  } else if (valid && record.discarded) {
    storage_state_ = proto::StorageState::kDiscarded;  // (still: nothing committed since)
  }
  discarded_ = storage_state_ == proto::StorageState::kDiscarded;
  boots_ = (valid ? record.boots : 0) + 1;
  activations_ = valid ? record.activations : 0;  // (counted on: a discarded set's too)
  const proto::StorageState loaded = storage_state_;
  store();  // the boot counted (and a discarded record replaced)
  if (storage_state_ != proto::StorageState::kWriteFailed) storage_state_ = loaded;
}

void Device::store() {
  if (storage_ == nullptr) return;
  StoredRecord& record = record_;
  record.boots = boots_;
  record.configured = configured_;
  record.discarded = discarded_ && !configured_;
  record.activations = activations_;
  memcpy(record.values, active_, sizeof record.values);
  uint8_t (&bytes)[kStoredRecordSize] = scratch_;
  record.encode(bytes);
  storage_state_ = !storage_->write(bytes, sizeof bytes) ? proto::StorageState::kWriteFailed
                   : configured_ ? proto::StorageState::kStored : proto::StorageState::kEmpty;
}

bool Device::pairing_from(Storage& storage) {
  pairing_storage_ = &storage;
  uint8_t bytes[kPairingRecordSize];
  PairingRecord record;
  if (!storage.read(bytes, sizeof bytes)) return true;  // nothing stored: unpaired
  if (!record.decode(bytes)) return false;
  pairing_ = record;
  return true;
}

proto::PairStatus Device::keep_pairing(const PairingRecord& next) {
  if (pairing_storage_ == nullptr) return proto::PairStatus::kNoStorage;
  uint8_t bytes[kPairingRecordSize];
  next.encode(bytes);
  if (!pairing_storage_->write(bytes, sizeof bytes)) return proto::PairStatus::kWriteFailed;
  pairing_ = next;  // only once it is kept: a failed write changes nothing
  ++pairing_changes_;
  return proto::PairStatus::kOk;
}

void Device::answer_pair(Sink& out, uint16_t req, const uint8_t* body, size_t len) {
  using namespace proto;
  PairMsg m;
  if (!PairMsg::decode(body, len, m)) return nak(req, Nak::kBadLength, static_cast<uint8_t>(MsgType::kPair));
  PairReplyMsg r;
  static const uint8_t kZero[model::kKeyBytes] = {};
  PairingRecord next = pairing_;
  if (busy()) r.status = static_cast<uint8_t>(PairStatus::kBusy);
  else if (equal_ct(m.key, kZero, sizeof kZero)) r.status = static_cast<uint8_t>(PairStatus::kBadValue);
  else {
    next.paired = true;
    memcpy(next.key, m.key, sizeof next.key);
    r.status = static_cast<uint8_t>(keep_pairing(next));
  }
  r.key_id = pairing_.key_id();  // the key the unit holds now, whatever the answer
  reply_to(out, req, r);
}

void Device::answer_wifi(Sink& out, uint16_t req, const uint8_t* body, size_t len) {
  using namespace proto;
  WifiMsg m;
  if (!WifiMsg::decode(body, len, m)) return nak(req, Nak::kBadLength, static_cast<uint8_t>(MsgType::kWifi));
  WifiReplyMsg r;
  if (busy()) r.status = static_cast<uint8_t>(PairStatus::kBusy);
  else if (!valid_ssid(m.ssid, sizeof m.ssid) || !valid_password(m.password, sizeof m.password)) {
    r.status = static_cast<uint8_t>(PairStatus::kBadValue);
  } else {
    PairingRecord next = pairing_;
    next.wifi_set = true;
    memset(next.ssid, 0, sizeof next.ssid);
    memset(next.password, 0, sizeof next.password);
    memcpy(next.ssid, m.ssid, sizeof m.ssid);
    memcpy(next.password, m.password, sizeof m.password);
    r.status = static_cast<uint8_t>(keep_pairing(next));
  }
  reply_to(out, req, r);
}

bool Device::authentic(uint8_t type, const uint8_t* body, size_t len, uint32_t counter,
                       const uint8_t* extra, size_t extra_len) {
  if (link_ != LinkKind::kNetwork || !pairing_.paired) return true;  // USB: physical access
  constexpr size_t kMac = proto::model::kMacBytes;
  bool ok = nonce_valid_ && counter > last_counter_ && len > kMac;
  if (ok) {
    const Bytes parts[] = {{proto::model::kMacDomain, sizeof proto::model::kMacDomain},
                           {nonce_, sizeof nonce_},
                           {&type, 1},
                           {body, len - kMac},
                           {extra, extra_len}};
    uint8_t mac[Sha256::kDigest];
    hmac_sha256(pairing_.key, sizeof pairing_.key, parts, 5, mac);
    ok = equal_ct(mac, body + len - kMac, kMac);
  }
  if (!ok) {
    ++auth_refused_;
    return false;
  }
  last_counter_ = counter;  // a replay of this request, or of any before it, is refused
  return true;
}

void Device::seal(uint8_t* body, size_t size, uint8_t type, uint16_t req,
                  const uint8_t* host_nonce, const uint8_t* unit_nonce, const uint8_t* extra,
                  size_t extra_len) {
  constexpr size_t kMac = proto::model::kMacBytes;
  if (!pairing_.paired) return;  // (the mac stays zeros: an unpaired unit signs nothing)
  uint8_t id[2];
  wire::put_u16(id, req);
  const Bytes parts[] = {{proto::model::kReplyDomain, sizeof proto::model::kReplyDomain},
                         {host_nonce, proto::model::kNonceBytes},
                         {unit_nonce, proto::model::kNonceBytes},
                         {&type, 1},
                         {id, 2},
                         {body, size - kMac},
                         {extra, extra_len}};
  uint8_t mac[Sha256::kDigest];
  hmac_sha256(pairing_.key, sizeof pairing_.key, parts, 7, mac);
  memcpy(body + size - kMac, mac, kMac);
}

void Device::stop_all() {
  streaming_ = false;
  checking_ = false;  // a COMMIT cut off by the session's end: nothing becomes active
}

void Device::reset_link() {
  rx_.clear();
  stop_all();
  nonce_valid_ = false;  // a new connection signs with its own session's nonce
}

// Splits bytes into frames at 0x00 through `rx` and calls on_frame(frame, len) with
// each one that COBS-decodes; empty frames (two delimiters in a row) are skipped.
template <class OnFrame>
static void split(FrameBuffer& rx, const uint8_t* data, size_t n, OnFrame on_frame) {
  for (size_t i = 0; i < n; ++i) {
    const uint8_t byte = data[i];
    if (byte != 0) {
      if (rx.len < sizeof rx.bytes) rx.bytes[rx.len++] = byte;
      else rx.overflow = true;
      continue;
    }
    if (rx.len > 0 && !rx.overflow) {
      uint8_t frame[FrameBuffer::kMaxFrame];
      const size_t len = cobs::decode(rx.bytes, rx.len, frame, sizeof frame);
      if (len > 0) on_frame(frame, len);
    }
    rx.clear();
  }
}

// A frame's header when its length and CRC-16 are valid.
static bool valid_frame(const uint8_t* frame, size_t n, uint8_t& type, uint16_t& req) {
  if (n < proto::kFrameOverhead) return false;
  uint16_t crc;
  wire::get_u16(frame + n - 2, crc);
  if (crc16_ccitt_false(frame, n - 2) != crc) return false;  // corrupted: the host retries
  type = frame[1];
  wire::get_u16(frame + 2, req);
  return true;
}

void Device::feed(const uint8_t* data, size_t n, uint64_t now_us) {
  split(rx_, data, n, [&](const uint8_t* frame, size_t len) { handle_frame(frame, len, now_us); });
}

bool Device::answer_side(const uint8_t* frame, size_t len, uint8_t type, uint16_t req, Sink& out,
                         bool setup) {
  const size_t body = len - proto::kFrameOverhead;
  // Reads change nothing and stop nothing: a guest may make them.
  if (type == static_cast<uint8_t>(MsgType::kHello) && body == proto::HelloMsg::kSize) {
    answer_hello(out, req);
    return true;
  }
  if (frame[0] != proto::kProtocolVersion) return false;
  if (type == static_cast<uint8_t>(MsgType::kStatus) && body == proto::StatusMsg::kSize) {
    answer_status(out, req, frame + 4, body);
    return true;
  }
  if (setup && type == static_cast<uint8_t>(MsgType::kPair)) {
    answer_pair(out, req, frame + 4, body);
    return true;
  }
  if (setup && type == static_cast<uint8_t>(MsgType::kWifi)) {
    answer_wifi(out, req, frame + 4, body);
    return true;
  }
  return false;
}

int Device::serve_guest(FrameBuffer& rx, const uint8_t* data, size_t n, Sink& out,
                        int& answered) {
  int refused = 0;
  split(rx, data, n, [&](const uint8_t* frame, size_t len) {
    uint8_t type;
    uint16_t req;
    if (!valid_frame(frame, len, type, req)) return;
    ++answered;
    if (answer_side(frame, len, type, req, out, false)) return;
    proto::NakMsg msg;
    msg.reason = static_cast<uint8_t>(proto::Nak::kBusy);
    msg.rejected_type = type;
    ++busy_refused_;
    ++refused;
    reply_to(out, req, msg);
  });
  return refused;
}

void Device::serve_setup(FrameBuffer& rx, const uint8_t* data, size_t n, Sink& out) {
  split(rx, data, n, [&](const uint8_t* frame, size_t len) {
    uint8_t type;
    uint16_t req;
    if (!valid_frame(frame, len, type, req)) return;
    if (answer_side(frame, len, type, req, out, true)) return;
    proto::NakMsg msg;
    msg.reason = static_cast<uint8_t>(proto::Nak::kBusy);  // the unit itself is on WiFi
    msg.rejected_type = type;
    reply_to(out, req, msg);
  });
}

void Device::send(Sink& sink, MsgType type, uint16_t request_id, const uint8_t* body, size_t n) {
  uint8_t frame[kMaxFrame];
  frame[0] = proto::kProtocolVersion;
  frame[1] = static_cast<uint8_t>(type);
  wire::put_u16(frame + 2, request_id);
  if (n > 0) memcpy(frame + 4, body, n);
  wire::put_u16(frame + 4 + n, crc16_ccitt_false(frame, 4 + n));
  uint8_t out[kMaxEncoded + 1];
  const size_t len = cobs::encode(frame, 6 + n, out);
  out[len] = 0;
  if (sink.write(out, len + 1)) return;
  ++frames_lost_;
  if (&sink == &sink_ && streaming_) {  // the peer stopped taking bytes: the stream is
    streaming_ = false;                 // dropped, and the unit serves what comes next
    ++streams_dropped_;
  }
}

void Device::nak(uint16_t request_id, proto::Nak reason, uint8_t rejected_type) {
  proto::NakMsg msg;
  msg.reason = static_cast<uint8_t>(reason);
  msg.rejected_type = rejected_type;
  reply(request_id, msg);
}

uint32_t Device::staged_crc32() const { return block_crc32(staged_); }

void Device::handle_frame(const uint8_t* frame, size_t n, uint64_t now_us) {
  using namespace proto;
  uint8_t type;
  uint16_t req;
  if (!valid_frame(frame, n, type, req)) return;
  const uint8_t version = frame[0];
  const uint8_t* body = frame + 4;
  const size_t len = n - kFrameOverhead;

  if (type == static_cast<uint8_t>(MsgType::kHello)) {  // answered across versions
    if (len != HelloMsg::kSize) return nak(req, Nak::kBadLength, type);
    return answer_hello(sink_, req);
  }
  if (version != kProtocolVersion) return nak(req, Nak::kBadVersion, type);

  switch (static_cast<MsgType>(type)) {
    case MsgType::kParamGet: {
      ParamGetMsg m;
      if (!ParamGetMsg::decode(body, len, m)) return nak(req, Nak::kBadLength, type);
      ParamValueMsg r;
      r.index = m.index;
      r.status = static_cast<uint8_t>(m.index < kParamCount ? ParamStatus::kOk : ParamStatus::kUnknownIndex);
      r.value = m.index < kParamCount ? staged_[m.index] : 0.0;
      return reply(req, r);
    }
    case MsgType::kParamSet: {
      ParamSetMsg m;
      if (!ParamSetMsg::decode(body, len, m)) return nak(req, Nak::kBadLength, type);
      ParamValueMsg r;
      r.index = m.index;
      if (m.index >= kParamCount) {
        r.status = static_cast<uint8_t>(ParamStatus::kUnknownIndex);
        r.value = 0.0;
        return reply(req, r);
      }
      if (busy()) r.status = static_cast<uint8_t>(ParamStatus::kBusy);
      else if (!normal(m.value)) r.status = static_cast<uint8_t>(ParamStatus::kNotFinite);
      else if (!accepts(kParams[m.index], m.value)) r.status = static_cast<uint8_t>(ParamStatus::kOutOfRange);
      else {
        staged_[m.index] = m.value;
        r.status = static_cast<uint8_t>(ParamStatus::kOk);
      }
      r.value = staged_[m.index];  // every set is answered with the value now staged
      return reply(req, r);
    }
    case MsgType::kCommit:
      return handle_commit(req, body, len, now_us);
    case MsgType::kStart: {
      StartMsg m;
      if (!StartMsg::decode(body, len, m)) return nak(req, Nak::kBadLength, type);
      if (!authentic(type, body, len, m.counter)) return nak(req, Nak::kUnauthenticated, type);
      if (busy()) return nak(req, Nak::kBusy, type);
      if (!configured_) return nak(req, Nak::kNotConfigured, type);
      if (m.mode > static_cast<uint8_t>(StartMode::kFast)) return nak(req, Nak::kBadArgument, type);
      mode_ = static_cast<StartMode>(m.mode);
      rm_.start(RmParams::from_block(active_));
      stream_hash_ = Sha256();
      streaming_ = true;
      stream_request_ = req;
      seq_ = 0;
      stream_start_us_ = now_us;
      period_us_ = static_cast<uint64_t>(active_[kSamplePeriodS] * 1e6 + 0.5);
      StartReplyMsg r;
      r.active_crc32 = active_crc32_;
      r.sample_period_s = active_[kSamplePeriodS];
      reply_in_session(req, r);
      if (streaming_) emit_sample();  // t = 0 (unless the reply found the link stalled)
      return;
    }
    case MsgType::kStop: {
      if (len != StopMsg::kSize) return nak(req, Nak::kBadLength, type);
      StopReplyMsg r;
      r.samples_sent = seq_;  // of the last stream
      streaming_ = false;  // (a COMMIT's check goes on: its own client waits for it)
      return reply(req, r);
    }
    case MsgType::kSession:
      if (len != SessionMsg::kSize) return nak(req, Nak::kBadLength, type);
      return handle_session(req, body, len, now_us);
    case MsgType::kPair:
    case MsgType::kWifi:
      if (link_ != LinkKind::kUsb) return nak(req, Nak::kUsbOnly, type);
      return type == static_cast<uint8_t>(MsgType::kPair) ? answer_pair(sink_, req, body, len)
                                                          : answer_wifi(sink_, req, body, len);
    case MsgType::kStatus:
      if (len != StatusMsg::kSize) return nak(req, Nak::kBadLength, type);
      return answer_status(sink_, req, body, len);
    default:
      return nak(req, Nak::kUnknownType, type);
  }
}

void Device::handle_commit(uint16_t req, const uint8_t* body, size_t len, uint64_t now_us) {
  using namespace proto;
  CommitMsg m;
  if (!CommitMsg::decode(body, len, m)) return nak(req, Nak::kBadLength, static_cast<uint8_t>(MsgType::kCommit));
  static_assert(sizeof scratch_ >= 8 * kParamCount, "the scratch holds a block");
  uint8_t (&staged)[8 * kParamCount] = *reinterpret_cast<uint8_t (*)[8 * kParamCount]>(scratch_);
  block_bytes(staged_, staged);
  if (!authentic(static_cast<uint8_t>(MsgType::kCommit), body, len, m.counter, staged,
                 sizeof staged)) {
    return nak(req, Nak::kUnauthenticated, static_cast<uint8_t>(MsgType::kCommit));
  }
  CommitReplyMsg r;
  if (checking_ && m.staged_crc32 == check_crc32_) {
    check_request_ = req;  // a retry: the answer goes to the latest try
    r.status = static_cast<uint8_t>(CommitStatus::kChecking);
  } else if (busy()) {
    r.status = static_cast<uint8_t>(CommitStatus::kBusy);
  } else if (m.staged_crc32 != staged_crc32()) {
    r.status = static_cast<uint8_t>(CommitStatus::kCrcMismatch);
  } else if (configured_ && memcmp(staged_, active_, sizeof active_) == 0) {
    // Active already (checked then): the same values bit for bit (the bytes the CRC
    // covers), not merely the same CRC32.
    if (storage_state_ == proto::StorageState::kWriteFailed) store();  // try to keep it again
    r.status = static_cast<uint8_t>(CommitStatus::kOk);
  } else if (refused_valid_ && digest_is(staged, sizeof staged, refused_digest_)) {
    r.status = refused_status_;  // flown and refused already: a retry gets the same answer
  } else if (!all_normal(staged_)) {
    r.status = static_cast<uint8_t>(CommitStatus::kNotFinite);
  } else if (!set_can_fly(staged_)) {
    r.status = static_cast<uint8_t>(CommitStatus::kInvalidSet);
  } else {
    // Fly the set before it becomes active: a set whose reference flight does not
    // land is never committed. poll() advances it; "checking" replies meanwhile.
    rm_.start(RmParams::from_block(staged_));
    checking_ = true;
    check_request_ = req;
    check_crc32_ = m.staged_crc32;
    check_progress_us_ = now_us;
    r.status = static_cast<uint8_t>(CommitStatus::kChecking);
  }
  r.active_crc32 = active_crc32_;
  r.activations = activations_;
  reply_in_session(req, r);
}

void Device::advance_check(uint64_t now_us) {
  for (int step = 0; checking_ && step < kBurst; ++step) {
    const ReferenceModel::Outcome outcome = rm_.advance();
    if (outcome != ReferenceModel::Outcome::kFlying) return finish_check(outcome);
  }
  const uint64_t every = static_cast<uint64_t>(proto::model::kCommitProgressS * 1e6);
  if (checking_ && now_us - check_progress_us_ >= every) {
    check_progress_us_ = now_us;
    proto::CommitReplyMsg r;
    r.status = static_cast<uint8_t>(proto::CommitStatus::kChecking);
    r.active_crc32 = active_crc32_;
    r.activations = activations_;
    reply_in_session(check_request_, r);
  }
}

void Device::finish_check(ReferenceModel::Outcome outcome) {
  using proto::CommitStatus;
  checking_ = false;
  proto::CommitReplyMsg r;
  if (outcome == ReferenceModel::Outcome::kLanded) {
    memcpy(active_, staged_, sizeof active_);
    active_crc32_ = check_crc32_;
    configured_ = true;
    discarded_ = false;
    ++activations_;
    store();  // before the answer: an OK means it is stored too (STATUS says if not)
    r.status = static_cast<uint8_t>(CommitStatus::kOk);
  } else {
    ++flights_failed_;
    r.status = static_cast<uint8_t>(outcome == ReferenceModel::Outcome::kTooLong
                                        ? CommitStatus::kFlightTooLong
                                        : CommitStatus::kFlightNotFinite);
    // The flight is a function of the block: remembered by the block's digest (the
    // staged set is the one flown: nothing stages while a check runs).
    uint8_t (&staged)[8 * proto::kParamCount] =
        *reinterpret_cast<uint8_t (*)[8 * proto::kParamCount]>(scratch_);
    block_bytes(staged_, staged);
    digest_of(staged, sizeof staged, refused_digest_);
    refused_status_ = r.status;
    refused_valid_ = true;
  }
  r.active_crc32 = active_crc32_;
  r.activations = activations_;
  reply_in_session(check_request_, r);
}

void Device::handle_session(uint16_t req, const uint8_t* body, size_t len, uint64_t now_us) {
  proto::SessionMsg m{};
  if (proto::SessionMsg::decode(body, len, m)) memcpy(host_nonce_, m.host_nonce, sizeof host_nonce_);
  proto::SessionReplyMsg r;
  r.was_streaming = streaming_ ? 1 : 0;
  r.stopped_samples = streaming_ ? seq_ : 0;
  stop_all();
  // A new session starts from the active set (the defaults before any COMMIT): a
  // departed host's half-finished push does not linger in the staged set.
  for (int i = 0; i < proto::kParamCount; ++i) {
    staged_[i] = configured_ ? active_[i] : proto::kParams[i].default_value;
  }
  r.sessions = ++sessions_;
  // The nonce: never the same twice on this unit (the boot and session counts, the
  // clock, the last nonce) and not to be guessed where the board has an RNG.
  uint8_t seed[16 + 4 + 4 + 8] = {};
  if (entropy_ != nullptr) entropy_(seed, 16);
  wire::put_u32(seed + 16, boots_);
  wire::put_u32(seed + 20, sessions_);
  wire::put_u64(seed + 24, now_us);
  Sha256 h;
  h.update(nonce_, sizeof nonce_);
  h.update(seed, sizeof seed);
  uint8_t digest[Sha256::kDigest];
  h.finish(digest);
  memcpy(nonce_, digest, sizeof nonce_);
  nonce_valid_ = true;
  last_counter_ = 0;
  memcpy(r.nonce, nonce_, sizeof r.nonce);
  reply_in_session(req, r);  // signed: only the paired unit can answer so
}

void Device::answer_hello(Sink& out, uint16_t req) {
  using namespace proto;
  HelloReplyMsg r;
  r.protocol_version = kProtocolVersion;
  r.param_count = kParamCount < 255 ? kParamCount : 255;  // (saturates: a u8 of every version)
  r.max_body = kMaxBody;
  r.table_crc32 = kTableCrc32;
  r.active_crc32 = active_crc32_;
  r.configured = configured_ ? 1 : 0;
  memcpy(r.firmware_version, firmware_version_, 16);
  memcpy(r.board, board_, 16);
  reply_to(out, req, r);
}

void Device::answer_status(Sink& out, uint16_t req, const uint8_t* body, size_t len) {
  using proto::UnitState;
  proto::StatusMsg m{};
  proto::StatusMsg::decode(body, len, m);  // (its length was checked)
  static const uint8_t kNoSession[proto::model::kNonceBytes] = {};
  proto::StatusReplyMsg r;
  r.configured = configured_ ? 1 : 0;
  r.active_crc32 = active_crc32_;
  r.state = static_cast<uint8_t>(streaming_ ? UnitState::kStreaming
                                 : checking_ ? UnitState::kChecking : UnitState::kIdle);
  r.sessions = sessions_;
  r.streams_dropped = streams_dropped_;
  r.frames_lost = frames_lost_;
  r.flights_failed = flights_failed_;
  r.busy_refused = busy_refused_;
  r.boots = boots_;
  r.storage = static_cast<uint8_t>(storage_state_);
  r.paired = pairing_.paired ? 1 : 0;
  r.key_id = pairing_.key_id();
  r.wifi_set = pairing_.wifi_set ? 1 : 0;
  r.auth_refused = auth_refused_;
  r.activations = activations_;
  // Signed over the request's own nonce: a guest (no session) gets a signed answer too.
  reply_sealed(out, req, r, m.nonce, kNoSession);
}

void Device::emit_sample() {
  proto::SampleMsg s;
  s.seq = seq_++;
  s.t_s = rm_.t();
  s.x_m = rm_.x();
  s.y_m = rm_.y();
  s.f_m = rm_.f_m();
  s.dac_code = dac_code(s.f_m, active_[proto::kAnalogOffsetM], active_[proto::kAnalogSpanM]);
  if (analog_ != nullptr) analog_->put(s.dac_code);
  uint8_t body[proto::SampleMsg::kSize];
  s.encode(body);
  // END's signature covers every sample: only a paired unit signs (no cost unpaired).
  if (pairing_.paired) stream_hash_.update(body, sizeof body);
  send(sink_, proto::SampleMsg::kType, stream_request_, body, sizeof body);
}

void Device::finish_stream(ReferenceModel::Outcome outcome) {
  using proto::EndStatus;
  proto::EndMsg e;
  e.samples = seq_;
  e.landing_time_s = rm_.landing_time_s();
  e.landing_range_m = rm_.landing_range_m();
  e.status = static_cast<uint8_t>(outcome == ReferenceModel::Outcome::kLanded ? EndStatus::kLanded
                                  : outcome == ReferenceModel::Outcome::kTooLong ? EndStatus::kTooLong
                                  : EndStatus::kNotFinite);
  if (outcome != ReferenceModel::Outcome::kLanded) ++flights_failed_;
  streaming_ = false;
  uint8_t digest[Sha256::kDigest];
  if (pairing_.paired) {
    Sha256 samples = stream_hash_;
    samples.finish(digest);
  }
  reply_in_session(stream_request_, e, digest, sizeof digest);  // (unpaired: unsigned)
}

int64_t Device::next_due_us(uint64_t now_us) const {
  if (checking_) return 0;
  if (!streaming_) return -1;
  if (mode_ == proto::StartMode::kFast) return 0;
  const uint64_t due = stream_start_us_ + static_cast<uint64_t>(seq_) * period_us_;
  return due > now_us ? static_cast<int64_t>(due - now_us) : 0;
}

void Device::poll(uint64_t now_us) {
  if (checking_) return advance_check(now_us);
  for (int burst = 0; streaming_ && burst < kBurst; ++burst) {
    if (mode_ == proto::StartMode::kPaced && next_due_us(now_us) > 0) return;
    const ReferenceModel::Outcome outcome = rm_.advance();
    if (outcome != ReferenceModel::Outcome::kFlying) return finish_stream(outcome);
    emit_sample();
  }
}

}  // namespace ocs
