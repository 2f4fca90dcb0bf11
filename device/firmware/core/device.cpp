#include "device.h"

#include <string.h>

#include "checksum.h"
#include "detmath.h"

namespace ocs {

using proto::MsgType;

static void copy16(char (&dst)[16], const char* src) {
  size_t i = 0;
  for (; i < 15 && src[i]; ++i) dst[i] = src[i];
  for (; i < 16; ++i) dst[i] = 0;
}

// The vehicle's cross-field rules, as sim.bounds.vehicle_problem states them:
// propellant lighter than the rocket and at most a fraction of it, and an ideal
// speed gain (the rocket equation) an unguided rocket can have, so every
// committed set's reference flight comes back down.
static bool vehicle_can_fly(const double* p) {
  const double m0 = p[proto::kMassKg], mp = p[proto::kFuelMassKg];
  if (!(mp < m0) || mp > proto::model::kMaxPropellantFraction * m0) return false;
  const double impulse = p[proto::kThrustN] * p[proto::kBurnTimeS];
  const double dv = mp <= 0 ? impulse / m0 : impulse / mp * detmath::log(m0 / (m0 - mp));
  return dv <= proto::model::kMaxIdealDeltaVMps;
}

Device::Device(const char* firmware_version, const char* board, Sink& sink) : sink_(sink) {
  copy16(firmware_version_, firmware_version);
  copy16(board_, board);
  for (int i = 0; i < proto::kParamCount; ++i) staged_[i] = active_[i] = proto::kParams[i].default_value;
}

void Device::reset_link() {
  rx_len_ = 0;
  rx_overflow_ = false;
  streaming_ = false;
}

void Device::feed(const uint8_t* data, size_t n, uint64_t now_us) {
  for (size_t i = 0; i < n; ++i) {
    const uint8_t byte = data[i];
    if (byte != 0) {
      if (rx_len_ < sizeof rx_) rx_[rx_len_++] = byte;
      else rx_overflow_ = true;  // too long for any valid frame: dropped at the delimiter
      continue;
    }
    if (rx_len_ > 0 && !rx_overflow_) {
      uint8_t frame[kMaxFrame];
      const size_t len = cobs::decode(rx_, rx_len_, frame, sizeof frame);
      if (len > 0) handle_frame(frame, len, now_us);
    }
    rx_len_ = 0;
    rx_overflow_ = false;
  }
}

void Device::send(MsgType type, uint16_t request_id, const uint8_t* body, size_t n) {
  uint8_t frame[kMaxFrame];
  frame[0] = proto::kProtocolVersion;
  frame[1] = static_cast<uint8_t>(type);
  wire::put_u16(frame + 2, request_id);
  if (n > 0) memcpy(frame + 4, body, n);
  wire::put_u16(frame + 4 + n, crc16_ccitt_false(frame, 4 + n));
  uint8_t out[kMaxEncoded + 1];
  const size_t len = cobs::encode(frame, 6 + n, out);
  out[len] = 0;
  sink_.write(out, len + 1);
}

void Device::nak(uint16_t request_id, proto::Nak reason, uint8_t rejected_type) {
  proto::NakMsg msg;
  msg.reason = static_cast<uint8_t>(reason);
  msg.rejected_type = rejected_type;
  reply(request_id, msg);
}

uint32_t Device::staged_crc32() const {
  uint8_t block[8 * proto::kParamCount];
  for (int i = 0; i < proto::kParamCount; ++i) wire::put_f64(block + 8 * i, staged_[i]);
  return crc32(block, sizeof block);
}

static bool accepts(const proto::ParamDef& d, double v) {
  if (!(v == v) || v - v != 0.0) return false;  // NaN or infinite
  const bool low = d.min_inclusive ? v >= d.minimum : v > d.minimum;
  const bool high = d.max_inclusive ? v <= d.maximum : v < d.maximum;
  return low && high;
}

RmParams Device::active_rm() const {
  using namespace proto;
  RmParams p;
  p.pitch_rad = active_[kPitchRad];
  p.wind_mps = active_[kReferenceWindMps];
  p.mass_kg = active_[kMassKg];
  p.fuel_mass_kg = active_[kFuelMassKg];
  p.burn_time_s = active_[kBurnTimeS];
  p.thrust_n = active_[kThrustN];
  p.caliber_m = active_[kCaliberM];
  p.launch_speed_mps = active_[kLaunchSpeedMps];
  p.drag_coefficient = active_[kDragCoefficient];
  p.sample_period_s = active_[kSamplePeriodS];
  return p;
}

void Device::handle_frame(const uint8_t* frame, size_t n, uint64_t now_us) {
  using namespace proto;
  if (n < kFrameOverhead) return;
  uint16_t crc;
  wire::get_u16(frame + n - 2, crc);
  if (crc16_ccitt_false(frame, n - 2) != crc) return;  // corrupted: dropped, the host retries
  const uint8_t version = frame[0];
  const uint8_t type = frame[1];
  uint16_t req;
  wire::get_u16(frame + 2, req);
  const uint8_t* body = frame + 4;
  const size_t len = n - kFrameOverhead;

  if (type == static_cast<uint8_t>(MsgType::kHello)) {  // answered across versions
    if (len != HelloMsg::kSize) return nak(req, Nak::kBadLength, type);
    HelloReplyMsg r;
    r.protocol_version = kProtocolVersion;
    r.param_count = kParamCount;
    r.max_body = kMaxBody;
    r.table_crc32 = kTableCrc32;
    r.active_crc32 = active_crc32_;
    r.configured = configured_ ? 1 : 0;
    memcpy(r.firmware_version, firmware_version_, 16);
    memcpy(r.board, board_, 16);
    return reply(req, r);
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
      if (streaming_) r.status = static_cast<uint8_t>(ParamStatus::kBusy);
      else if (!accepts(kParams[m.index], m.value)) r.status = static_cast<uint8_t>(ParamStatus::kOutOfRange);
      else {
        staged_[m.index] = m.value;
        r.status = static_cast<uint8_t>(ParamStatus::kOk);
      }
      r.value = staged_[m.index];  // every set is answered with the value now staged
      return reply(req, r);
    }
    case MsgType::kCommit: {
      CommitMsg m;
      if (!CommitMsg::decode(body, len, m)) return nak(req, Nak::kBadLength, type);
      CommitReplyMsg r;
      if (streaming_) r.status = static_cast<uint8_t>(CommitStatus::kBusy);
      else if (m.staged_crc32 != staged_crc32()) r.status = static_cast<uint8_t>(CommitStatus::kCrcMismatch);
      else if (!vehicle_can_fly(staged_)) r.status = static_cast<uint8_t>(CommitStatus::kInvalidSet);
      else {
        memcpy(active_, staged_, sizeof active_);
        active_crc32_ = m.staged_crc32;
        configured_ = true;
        r.status = static_cast<uint8_t>(CommitStatus::kOk);
      }
      r.active_crc32 = active_crc32_;
      return reply(req, r);
    }
    case MsgType::kStart: {
      StartMsg m;
      if (!StartMsg::decode(body, len, m)) return nak(req, Nak::kBadLength, type);
      if (streaming_) return nak(req, Nak::kBusy, type);
      if (!configured_) return nak(req, Nak::kNotConfigured, type);
      if (m.mode > static_cast<uint8_t>(StartMode::kFast)) return nak(req, Nak::kBadArgument, type);
      mode_ = static_cast<StartMode>(m.mode);
      rm_.start(active_rm());
      streaming_ = true;
      stream_request_ = req;
      seq_ = 0;
      stream_start_us_ = now_us;
      period_us_ = static_cast<uint64_t>(active_[kSamplePeriodS] * 1e6 + 0.5);
      StartReplyMsg r;
      r.active_crc32 = active_crc32_;
      r.sample_period_s = active_[kSamplePeriodS];
      reply(req, r);
      return emit_sample();  // t = 0
    }
    case MsgType::kStop: {
      if (len != StopMsg::kSize) return nak(req, Nak::kBadLength, type);
      StopReplyMsg r;
      r.samples_sent = seq_;
      streaming_ = false;
      return reply(req, r);
    }
    default:
      return nak(req, Nak::kUnknownType, type);
  }
}

void Device::emit_sample() {
  proto::SampleMsg s;
  s.seq = seq_++;
  s.t_s = rm_.t();
  s.x_m = rm_.x();
  s.y_m = rm_.y();
  s.f_m = rm_.f_m();
  reply(stream_request_, s);
}

void Device::finish_stream() {
  proto::EndMsg e;
  e.samples = seq_;
  e.landing_time_s = rm_.landing_time_s();
  e.landing_range_m = rm_.landing_range_m();
  streaming_ = false;
  reply(stream_request_, e);
}

int64_t Device::next_due_us(uint64_t now_us) const {
  if (!streaming_) return -1;
  if (mode_ == proto::StartMode::kFast) return 0;
  const uint64_t due = stream_start_us_ + static_cast<uint64_t>(seq_) * period_us_;
  return due > now_us ? static_cast<int64_t>(due - now_us) : 0;
}

void Device::poll(uint64_t now_us) {
  for (int burst = 0; streaming_ && burst < kFastBurst; ++burst) {
    if (mode_ == proto::StartMode::kPaced && next_due_us(now_us) > 0) return;
    if (!rm_.advance()) return finish_stream();
    emit_sample();
  }
}

}  // namespace ocs
