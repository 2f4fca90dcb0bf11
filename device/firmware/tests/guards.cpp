// The firmware's own guards, driven directly (the host build's compiler, the same
// core): sets no host can stage through PARAM_SET, and a link that stops taking
// bytes. Prints "ok NAME" per check; exits 1 at the first failure.
//
//   make -C device/firmware guards && device/firmware/build/tests/guards
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/checksum.h"
#include "../core/cobs.h"
#include "../core/device.h"

namespace ocs {

// Reaches the staged and active sets directly (the only friend of Device).
struct DeviceTest {
  static void stage(Device& d, int i, double v) { d.staged_[i] = v; }
  static void activate(Device& d, int i, double v) { d.active_[i] = v; }
  static uint32_t staged_crc(const Device& d) { return d.staged_crc32(); }
  static uint32_t flights_failed(const Device& d) { return d.flights_failed_; }
  static uint32_t streams_dropped(const Device& d) { return d.streams_dropped_; }
};

}  // namespace ocs

namespace {

using namespace ocs;
using proto::MsgType;

[[noreturn]] void fail(const char* what) {
  printf("FAILED %s\n", what);
  exit(1);
}

void check(bool ok, const char* what) {
  if (!ok) fail(what);
}

// Decodes what the device writes; can be told to refuse every write.
class RecordingSink : public Sink {
 public:
  bool refuse = false;
  int frames = 0;
  uint8_t last_type = 0;
  uint8_t last_body[proto::kMaxBody] = {};
  bool write(const uint8_t* data, size_t n) override {
    if (refuse) return false;
    uint8_t frame[Device::kMaxFrame];
    const size_t len = cobs::decode(data, n - 1, frame, sizeof frame);
    if (len < proto::kFrameOverhead) fail("the device wrote an invalid frame");
    ++frames;
    last_type = frame[1];
    memcpy(last_body, frame + 4, len - proto::kFrameOverhead);
    return true;
  }
};

void send(Device& dev, MsgType type, uint16_t req, const uint8_t* body, size_t n, uint64_t t) {
  uint8_t frame[Device::kMaxFrame];
  frame[0] = proto::kProtocolVersion;
  frame[1] = static_cast<uint8_t>(type);
  wire::put_u16(frame + 2, req);
  memcpy(frame + 4, body, n);
  wire::put_u16(frame + 4 + n, crc16_ccitt_false(frame, 4 + n));
  uint8_t out[Device::kMaxEncoded + 1];
  const size_t len = cobs::encode(frame, 6 + n, out);
  out[len] = 0;
  dev.feed(out, len + 1, t);
}

void commit(Device& dev, uint32_t crc, uint64_t t) {
  uint8_t body[4];
  wire::put_u32(body, crc);
  send(dev, MsgType::kCommit, 9, body, sizeof body, t);
}

// The runaway set: 10 t, 9,999 kg of propellant, 10 MN for 600 s.
void stage_runaway(Device& dev) {
  DeviceTest::stage(dev, proto::kMassKg, 1e4);
  DeviceTest::stage(dev, proto::kFuelMassKg, 9999.0);
  DeviceTest::stage(dev, proto::kThrustN, 1e7);
  DeviceTest::stage(dev, proto::kBurnTimeS, 600.0);
}

RmParams study() {
  RmParams p;
  p.pitch_rad = proto::kParams[proto::kPitchRad].default_value;
  p.wind_mps = proto::kParams[proto::kReferenceWindMps].default_value;
  p.mass_kg = proto::kParams[proto::kMassKg].default_value;
  p.fuel_mass_kg = proto::kParams[proto::kFuelMassKg].default_value;
  p.burn_time_s = proto::kParams[proto::kBurnTimeS].default_value;
  p.thrust_n = proto::kParams[proto::kThrustN].default_value;
  p.caliber_m = proto::kParams[proto::kCaliberM].default_value;
  p.launch_speed_mps = proto::kParams[proto::kLaunchSpeedMps].default_value;
  p.drag_coefficient = proto::kParams[proto::kDragCoefficient].default_value;
  p.sample_period_s = 0.01;
  return p;
}

ReferenceModel::Outcome fly(const RmParams& p, uint32_t& steps, double& t) {
  static ReferenceModel rm;
  rm.start(p);
  ReferenceModel::Outcome outcome;
  steps = 0;
  while ((outcome = rm.advance()) == ReferenceModel::Outcome::kFlying) ++steps;
  t = rm.t();
  return outcome;
}

}  // namespace

int main() {
  uint32_t steps;
  double t;

  check(fly(study(), steps, t) == ReferenceModel::Outcome::kLanded, "the study's set lands");
  puts("ok rm_lands");

  RmParams runaway = study();
  runaway.mass_kg = 1e4, runaway.fuel_mass_kg = 9999.0, runaway.thrust_n = 1e7;
  runaway.burn_time_s = 600.0;
  check(fly(runaway, steps, t) == ReferenceModel::Outcome::kTooLong, "a runaway RM ends too_long");
  check(t <= proto::model::kMaxFlightTimeS && steps <= 100001, "it ends at the maximum time");
  printf("ok rm_too_long steps=%u t=%.2f\n", steps, t);

  RmParams denormal = study();
  denormal.launch_speed_mps = 5e-324;
  check(fly(denormal, steps, t) == ReferenceModel::Outcome::kNotFinite, "5e-324 m/s ends not_finite");
  check(steps < 10, "at once");
  printf("ok rm_not_finite steps=%u\n", steps);

  {  // COMMIT flies the set first: the vehicle rules forbid the runaway set...
    RecordingSink sink;
    Device dev("test", "guards", sink);
    stage_runaway(dev);
    commit(dev, DeviceTest::staged_crc(dev), 0);
    check(sink.last_body[0] == static_cast<uint8_t>(proto::CommitStatus::kInvalidSet),
          "the runaway set breaks the vehicle rules: invalid_set");
    puts("ok commit_refuses_the_runaway_set");
  }

  {  // ...and a set within them whose reference flight is not finite is refused too
    // (1e-300 m/s: normal, far below the table's 1 m/s, so only reachable here)
    RecordingSink sink;
    Device dev("test", "guards", sink);
    DeviceTest::stage(dev, proto::kLaunchSpeedMps, 1e-300);
    commit(dev, DeviceTest::staged_crc(dev), 0);
    check(sink.last_type == static_cast<uint8_t>(MsgType::kCommitReply), "a COMMIT reply");
    check(sink.last_body[0] == static_cast<uint8_t>(proto::CommitStatus::kChecking), "checking");
    uint64_t now = 0;
    int polls = 0;
    while (dev.checking() && polls < 1000000) dev.poll(now += 1000), ++polls;
    check(!dev.checking(), "the check ends");
    check(sink.last_body[0] == static_cast<uint8_t>(proto::CommitStatus::kFlightNotFinite),
          "its flight is refused: flight_not_finite");
    check(!dev.configured() && DeviceTest::flights_failed(dev) == 1, "nothing became active");
    printf("ok commit_refuses_a_flight_that_is_not_finite polls=%d\n", polls);
  }

  {  // a subnormal staged value (PARAM_SET refuses one; COMMIT checks again)
    RecordingSink sink;
    Device dev("test", "guards", sink);
    DeviceTest::stage(dev, proto::kReferenceWindMps, DBL_MIN / 4);
    commit(dev, DeviceTest::staged_crc(dev), 0);
    check(sink.last_body[0] == static_cast<uint8_t>(proto::CommitStatus::kNotFinite),
          "a subnormal staged value: not_finite");
    check(!dev.configured() && !dev.checking(), "nothing became active");
    puts("ok commit_refuses_a_subnormal_value");
  }

  {  // a stream whose RM stops landing ends with END too_long, not forever
    RecordingSink sink;
    Device dev("test", "guards", sink);
    commit(dev, DeviceTest::staged_crc(dev), 0);  // the defaults: the study's rocket
    uint64_t now = 0;
    while (dev.checking()) dev.poll(now += 1000);
    check(dev.configured(), "the defaults commit");
    DeviceTest::activate(dev, proto::kMassKg, 1e4);  // as if the active set were a runaway
    DeviceTest::activate(dev, proto::kFuelMassKg, 9999.0);
    DeviceTest::activate(dev, proto::kThrustN, 1e7);
    DeviceTest::activate(dev, proto::kBurnTimeS, 600.0);
    const uint8_t fast = static_cast<uint8_t>(proto::StartMode::kFast);
    send(dev, MsgType::kStart, 11, &fast, 1, now);
    int frames = 0;
    while (dev.streaming() && frames < 1000000) dev.poll(now += 1000), frames = sink.frames;
    check(!dev.streaming(), "the stream ends");
    check(sink.last_type == static_cast<uint8_t>(MsgType::kEnd), "with END");
    check(sink.last_body[20] == static_cast<uint8_t>(proto::EndStatus::kTooLong), "too_long");
    printf("ok stream_ends_too_long frames=%d\n", sink.frames);

    // A link that stops taking bytes: the stream is dropped at the first lost
    // sample, counted, and the next request is answered.
    const int restored[] = {proto::kMassKg, proto::kFuelMassKg, proto::kThrustN, proto::kBurnTimeS};
    for (int i : restored) {
      DeviceTest::activate(dev, i, proto::kParams[i].default_value);
    }
    send(dev, MsgType::kStart, 12, &fast, 1, now);
    check(dev.streaming(), "a second stream starts");
    sink.refuse = true;
    dev.poll(now += 1000);
    check(!dev.streaming() && DeviceTest::streams_dropped(dev) == 1, "a stalled link drops it");
    sink.refuse = false;
    send(dev, MsgType::kStatus, 13, nullptr, 0, now);
    check(sink.last_type == static_cast<uint8_t>(MsgType::kStatusReply), "the next is answered");
    puts("ok a_stalled_link_drops_the_stream");
  }
  return 0;
}
