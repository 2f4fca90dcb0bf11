// The firmware's own guards, driven directly (the host build's compiler, the same
// core): sets no host can stage through PARAM_SET, and a link that stops taking
// bytes, and the TCP sessions (ocs/link.h) with in-memory channels on a simulated
// clock. Prints "ok NAME" per check; exits 1 at the first failure.
//
//   make -C device/firmware guards && device/firmware/build/tests/guards
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ocs/checksum.h"
#include "ocs/cobs.h"
#include "ocs/device.h"
#include "ocs/link.h"
#include "ocs/page_ring.h"
#include "ocs/sha256.h"

namespace ocs {

// Reaches the staged and active sets directly (the only friend of Device).
struct DeviceTest {
  static void stage(Device& d, int i, double v) { d.staged_[i] = v; }
  static void activate(Device& d, int i, double v) { d.active_[i] = v; }
  static uint32_t staged_crc(const Device& d) { return d.staged_crc32(); }
  static double staged(const Device& d, int i) { return d.staged_[i]; }
  static double active(const Device& d, int i) { return d.active_[i]; }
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

size_t frame_bytes(MsgType type, uint16_t req, const uint8_t* body, size_t n, uint8_t* out) {
  uint8_t frame[Device::kMaxFrame];
  frame[0] = proto::kProtocolVersion;
  frame[1] = static_cast<uint8_t>(type);
  wire::put_u16(frame + 2, req);
  memcpy(frame + 4, body, n);
  wire::put_u16(frame + 4 + n, crc16_ccitt_false(frame, 4 + n));
  out[0] = 0;
  const size_t len = cobs::encode(frame, 6 + n, out + 1);
  out[len + 1] = 0;
  return len + 2;
}

void send(Device& dev, MsgType type, uint16_t req, const uint8_t* body, size_t n, uint64_t t) {
  uint8_t bytes[Device::kMaxEncoded + 2];
  dev.feed(bytes, frame_bytes(type, req, body, n, bytes), t);
}

// Unsigned bodies (counter and MAC zero): what a USB link or an unpaired unit takes.
struct CommitBody {
  uint8_t bytes[proto::CommitMsg::kSize] = {};
  explicit CommitBody(uint32_t crc) { wire::put_u32(bytes, crc); }
};
struct StartBody {
  uint8_t bytes[proto::StartMsg::kSize] = {};
  explicit StartBody(proto::StartMode mode) { bytes[0] = static_cast<uint8_t>(mode); }
};

void commit(Device& dev, uint32_t crc, uint64_t t) {
  const CommitBody body(crc);
  send(dev, MsgType::kCommit, 9, body.bytes, sizeof body.bytes, t);
}

// The runaway set: 10 t, 9,999 kg of propellant, 10 MN for 600 s.
void stage_runaway(Device& dev) {
  DeviceTest::stage(dev, proto::kMassKg, 1e4);
  DeviceTest::stage(dev, proto::kFuelMassKg, 9999.0);
  DeviceTest::stage(dev, proto::kThrustN, 1e7);  // the motor's two points
  DeviceTest::stage(dev, proto::kThrustN + 1, 1e7);
  DeviceTest::stage(dev, proto::kThrustTimeS + 1, 600.0);
}

// What a hostile host does to a CRC32: the low 32 bits of staged value `index` (its
// mantissa's lowest) chosen so that the staged block's CRC32 is `target`. CRC32 is
// affine over GF(2): each bit's effect, reduced to a basis by its top bit, solves it.
void forge_staged_crc(Device& dev, int index, uint32_t target) {
  uint64_t bits;
  double value = DeviceTest::staged(dev, index);
  memcpy(&bits, &value, sizeof bits);
  auto crc_with = [&](uint32_t low) {
    const uint64_t b = (bits & ~0xFFFFFFFFull) | low;
    double v;
    memcpy(&v, &b, sizeof v);
    DeviceTest::stage(dev, index, v);
    return DeviceTest::staged_crc(dev);
  };
  const uint32_t base = crc_with(0);
  uint32_t basis[32] = {}, tags[32] = {};
  for (int i = 0; i < 32; ++i) {
    uint32_t effect = crc_with(1u << i) ^ base, tag = 1u << i;
    for (int top = 31; top >= 0 && effect != 0; --top) {
      if (!(effect >> top & 1)) continue;
      if (basis[top] == 0) {
        basis[top] = effect, tags[top] = tag;
        break;
      }
      effect ^= basis[top], tag ^= tags[top];
    }
  }
  uint32_t want = target ^ base, chosen = 0;
  for (int top = 31; top >= 0; --top) {
    if (!(want >> top & 1)) continue;
    check(basis[top] != 0, "four bytes reach every CRC32");
    want ^= basis[top], chosen ^= tags[top];
  }
  crc_with(chosen);
  check(DeviceTest::staged_crc(dev) == target, "the forged CRC32 is the target");
}

uint64_t finish_check(Device& dev, uint64_t now) {
  while (dev.checking()) dev.poll(now += 1000);
  return now;
}

// The table's defaults (the study's vehicle) as the RM reads them.
double g_defaults[proto::kParamCount];

RmParams study() {
  for (int i = 0; i < proto::kParamCount; ++i) g_defaults[i] = proto::kParams[i].default_value;
  return RmParams::from_block(g_defaults);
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


// ---- TCP sessions on in-memory channels and a simulated clock ----

uint64_t g_clock_us = 0;
uint64_t sim_clock() { return g_clock_us; }

// A peer's connection: what it sent (read by the unit), and how many more bytes
// it takes before its receive window is full.
class MemChannel : public Channel {
 public:
  uint8_t in[4096];
  size_t in_len = 0, in_pos = 0;
  size_t room = 1u << 30;  // bytes the peer still takes
  size_t out_bytes = 0;
  int out_frames = 0;  // delimiters written
  uint8_t last_type = 0;
  bool peer_closed = false, shut = false, closed = false;
  bool reset = false;  // the peer closed or reset it: every write fails at once
  int waits = 0;  // wait_writable calls: a dead channel must not be waited on
  FrameBuffer rx;  // the peer's view of what the unit wrote

  void send(const uint8_t* data, size_t n) {
    memcpy(in + in_len, data, n);
    in_len += n;
  }
  long read_some(uint8_t* buf, size_t n) override {
    if (in_pos == in_len) return peer_closed ? -1 : 0;
    size_t k = in_len - in_pos < n ? in_len - in_pos : n;
    memcpy(buf, in + in_pos, k);
    in_pos += k;
    return static_cast<long>(k);
  }
  long write_some(const uint8_t* data, size_t n) override {
    if (reset) return -1;
    const size_t k = n < room ? n : room;
    room -= k;
    out_bytes += k;
    for (size_t i = 0; i < k; ++i) {
      if (data[i] != 0) {
        if (rx.len < sizeof rx.bytes) rx.bytes[rx.len++] = data[i];
        continue;
      }
      uint8_t frame[Device::kMaxFrame];
      if (rx.len > 0 && cobs::decode(rx.bytes, rx.len, frame, sizeof frame) >= 2) last_type = frame[1];
      ++out_frames;
      rx.clear();
    }
    return static_cast<long>(k);
  }
  void wait_writable(uint32_t max_us) override {
    g_clock_us += max_us;  // time passes
    ++waits;
  }
  void shutdown_write() override { shut = true; }
  void close() override { closed = true; }
};

void send_to(MemChannel& peer, MsgType type, uint16_t req, const uint8_t* body = nullptr,
             size_t n = 0) {
  uint8_t bytes[Device::kMaxEncoded + 2];
  peer.send(bytes, frame_bytes(type, req, body, n, bytes));
}

void check_sessions() {
  const uint64_t write_timeout = static_cast<uint64_t>(proto::model::kWriteTimeoutS * 1e6);
  ChannelSink holder_sink(sim_clock, write_timeout);
  ChannelSink guest_sink(sim_clock, 0);
  Device dev("test", "sessions", holder_sink);
  TcpSessions sessions(dev, holder_sink, guest_sink, sim_clock);
  MemChannel holder, guest;
  sessions.connected(&holder);
  static const uint8_t kNonce[16] = {};
  send_to(holder, MsgType::kSession, 1, kNonce, sizeof kNonce);
  const CommitBody crc(DeviceTest::staged_crc(dev));
  send_to(holder, MsgType::kCommit, 2, crc.bytes, sizeof crc.bytes);
  for (int i = 0; i < 100000 && !dev.configured(); ++i) sessions.serve(), g_clock_us += 1000;
  check(dev.configured(), "the holder commits the defaults");
  const StartBody paced(proto::StartMode::kPaced);
  send_to(holder, MsgType::kStart, 3, paced.bytes, sizeof paced.bytes);
  sessions.serve();
  check(dev.streaming(), "the holder's paced stream runs");

  // A guest that floods HELLOs and reads nothing: never waited on, closed at its
  // first reply that does not fit; the holder's stream goes on meanwhile.
  check(sessions.wants_connection(), "a guest slot is free");
  sessions.connected(&guest);
  guest.room = 100;  // two HELLO replies' worth, then full
  for (int i = 0; i < 60; ++i) send_to(guest, MsgType::kHello, static_cast<uint16_t>(10 + i));
  const uint64_t before = g_clock_us;
  const int samples_before = holder.out_frames;
  sessions.serve();
  check(guest.closed && sessions.guest() == nullptr, "the stalled guest is closed");
  check(g_clock_us == before, "without waiting on it");
  for (int i = 0; i < 50; ++i) g_clock_us += 10000, sessions.serve();
  check(dev.streaming() && holder.out_frames > samples_before + 40, "the stream went on");
  puts("ok a_guest_that_does_not_read_is_closed_and_the_holder_streams_on");

  // A guest asking for a session: NAK busy, shut for writing, closed at its deadline.
  MemChannel second;
  sessions.connected(&second);
  send_to(second, MsgType::kSession, 90, kNonce, sizeof kNonce);
  sessions.serve();
  check(second.last_type == static_cast<uint8_t>(MsgType::kNak) && second.shut, "busy, then shut");
  g_clock_us += static_cast<uint64_t>(proto::model::kGuestTimeoutS * 1e6) + 1;
  sessions.serve();
  check(second.closed && sessions.guest() == nullptr, "closed at its deadline");
  puts("ok a_guest_session_is_answered_busy");

  // The holder leaves while a guest has sent half a frame: the guest holds the unit
  // now, its half frame kept, and the stream of the holder that left is over.
  MemChannel heir;
  sessions.connected(&heir);
  uint8_t hello[Device::kMaxEncoded + 2];
  const size_t n = frame_bytes(MsgType::kHello, 77, nullptr, 0, hello);
  heir.send(hello, n / 2);
  sessions.serve();
  holder.peer_closed = true;
  sessions.serve();
  check(holder.closed && sessions.holder() == &heir && !dev.streaming(), "the guest succeeds");
  heir.send(hello + n / 2, n - n / 2);
  sessions.serve();
  check(heir.last_type == static_cast<uint8_t>(MsgType::kHelloReply), "its split HELLO answered");
  puts("ok a_guest_succeeds_a_holder_that_left");

  // A holder that says nothing for kIdleTimeoutS while nothing runs is closed.
  g_clock_us += static_cast<uint64_t>(proto::model::kIdleTimeoutS * 1e6) + 1;
  sessions.serve();
  check(heir.closed && sessions.holder() == nullptr, "an idle holder is closed");
  puts("ok an_idle_holder_is_closed");

  // A holder that starts a stream, stops reading and pipelines 12 STATUS requests:
  // the first frame it does not take costs one write bound, the rest nothing; it
  // loses its session at the next reply it does not take, and another host's HELLO
  // is answered within about the bound.
  {
    MemChannel stuck, other;
    sessions.connected(&stuck);
    send_to(stuck, MsgType::kSession, 1, kNonce, sizeof kNonce);
    sessions.serve();
    send_to(stuck, MsgType::kStart, 2, paced.bytes, sizeof paced.bytes);
    stuck.room = 0;  // its receive window is full from here on
    const uint64_t start = g_clock_us;
    static const uint8_t kStatusNonce[16] = {};
    for (int i = 0; i < 12; ++i) {
      send_to(stuck, MsgType::kStatus, static_cast<uint16_t>(20 + i), kStatusNonce,
              sizeof kStatusNonce);
    }
    sessions.connected(&other);
    send_to(other, MsgType::kHello, 99);
    for (int i = 0; i < 20 && other.last_type == 0; ++i) sessions.serve(), g_clock_us += 1000;
    const uint64_t waited = g_clock_us - start;
    check(stuck.closed && sessions.holder() == &other,
          "the holder that does not read loses its session");
    check(other.last_type == static_cast<uint8_t>(MsgType::kHelloReply), "the other host is answered");
    check(waited <= write_timeout + 100000, "within the write bound (and a little)");
    printf("ok a_holder_that_does_not_read_loses_its_session waited_us=%llu\n",
           static_cast<unsigned long long>(waited));

    // The holder's peer resets the connection mid-write: every write fails at once,
    // nothing waits on the dead channel, and the holder is closed.
    send_to(other, MsgType::kSession, 100, kNonce, sizeof kNonce);
    sessions.serve();
    send_to(other, MsgType::kStart, 101, paced.bytes, sizeof paced.bytes);
    other.reset = true;
    const int waits_before = other.waits;
    for (int i = 0; i < 10; ++i) sessions.serve(), g_clock_us += 10000;
    check(other.closed && sessions.holder() == nullptr, "a reset holder is closed");
    check(other.waits == waits_before, "without waiting on its dead channel");
    puts("ok a_reset_holder_is_closed_without_a_wait");
  }
}

// Flash pages in RAM, erased (0xFF) at first; `refuse` makes the controller fail,
// `tear` leaves the next programmed page half written (a power cut).
struct RamFlash : PageFlash {
  uint8_t bytes[12][kPageBytes];
  bool refuse = false;
  int tear_at = -1;  // the program call (counted from 0) a power cut tears; later ones are lost
  int programs = 0;
  RamFlash() { memset(bytes, 0xFF, sizeof bytes); }
  const uint8_t* page(uint32_t index) const override { return bytes[index]; }
  bool program(uint32_t index, const uint32_t (&words)[kPageBytes / 4]) override {
    if (refuse) return false;
    const int call = programs++;
    if (tear_at >= 0 && call > tear_at) return true;  // (the power is gone: nothing lands)
    const bool torn = call == tear_at;
    memcpy(bytes[index], words, torn ? kPageBytes / 8 : kPageBytes);
    if (torn) memset(bytes[index] + kPageBytes / 8, 0xFF, kPageBytes - kPageBytes / 8);
    return true;
  }
};

// NVS in RAM: a record whose size is not asked for reads as zeros.
struct RamStorage : Storage {
  uint8_t data[4096] = {};  // (the stored record is about 2 KB)
  size_t n = 0;
  bool read(uint8_t* out, size_t k) override {
    if (n == 0) return false;
    if (n != k) memset(out, 0, k);
    else memcpy(out, data, k);
    return true;
  }
  bool write(const uint8_t* in, size_t k) override {
    memcpy(data, in, k);
    n = k;
    return true;
  }
};

// The ESP32's USB serial link (Device::serve_setup): PAIR and WIFI taken and kept,
// reads answered, everything else busy; on the network link PAIR is usb_only.
void check_setup_link() {
  RecordingSink wifi_sink, usb;
  Device dev("test", "setup", wifi_sink);
  dev.set_link(LinkKind::kNetwork);
  RamStorage nvs;
  dev.pairing_from(nvs);
  check(!dev.pairing().paired, "nothing stored: unpaired");
  FrameBuffer rx;
  uint8_t bytes[Device::kMaxEncoded + 2];
  uint8_t key[32];
  for (int i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(i + 1);
  dev.serve_setup(rx, bytes, frame_bytes(MsgType::kPair, 1, key, sizeof key, bytes), usb);
  check(usb.last_type == static_cast<uint8_t>(MsgType::kPairReply) &&
            usb.last_body[0] == static_cast<uint8_t>(proto::PairStatus::kOk),
        "PAIR over the setup link is answered ok");
  check(dev.pairing().paired && nvs.n == kPairingRecordSize, "and kept in NVS");
  uint8_t wifi[proto::WifiMsg::kSize] = {};
  memcpy(wifi, "OCS field", 9);
  memcpy(wifi + 32, "short", 5);  // a WPA2 passphrase needs 8
  dev.serve_setup(rx, bytes, frame_bytes(MsgType::kWifi, 2, wifi, sizeof wifi, bytes), usb);
  check(usb.last_body[0] == static_cast<uint8_t>(proto::PairStatus::kBadValue) &&
            !dev.pairing().wifi_set,
        "a short password is refused and nothing changes");
  memcpy(wifi + 32, "long enough", 11);
  dev.serve_setup(rx, bytes, frame_bytes(MsgType::kWifi, 3, wifi, sizeof wifi, bytes), usb);
  check(usb.last_body[0] == static_cast<uint8_t>(proto::PairStatus::kOk) && dev.pairing().wifi_set &&
            strcmp(dev.pairing().ssid, "OCS field") == 0 &&
            strcmp(dev.pairing().password, "long enough") == 0,
        "WIFI is kept");
  const StartBody start(proto::StartMode::kFast);
  dev.serve_setup(rx, bytes, frame_bytes(MsgType::kStart, 4, start.bytes, sizeof start.bytes, bytes),
                  usb);
  check(usb.last_type == static_cast<uint8_t>(MsgType::kNak) &&
            usb.last_body[0] == static_cast<uint8_t>(proto::Nak::kBusy),
        "the setup link starts no stream");
  dev.feed(bytes, frame_bytes(MsgType::kPair, 5, key, sizeof key, bytes), 0);
  check(wifi_sink.last_type == static_cast<uint8_t>(MsgType::kNak) &&
            wifi_sink.last_body[0] == static_cast<uint8_t>(proto::Nak::kUsbOnly),
        "PAIR on the network link is usb_only");
  Device rebooted("test", "setup", wifi_sink);
  rebooted.pairing_from(nvs);
  check(rebooted.pairing().paired && rebooted.pairing().key_id() == dev.pairing().key_id() &&
            rebooted.pairing().wifi_set,
        "the pairing is read back at boot");
  nvs.data[10] ^= 1;
  Device corrupt("test", "setup", wifi_sink);
  corrupt.pairing_from(nvs);
  check(!corrupt.pairing().paired && !corrupt.pairing().wifi_set, "a corrupt record is not used");
  puts("ok the_setup_link_pairs_and_nothing_else");
}

void print_hex(const char* label, const uint8_t (&digest)[Sha256::kDigest]) {
  printf("%s ", label);
  for (uint8_t b : digest) printf("%02x", b);
  printf("\n");
}

// Digests for the Python test to compare with hashlib/hmac: around the padding's
// block boundaries, split updates, a short and a longer-than-a-block HMAC key.
void print_digests() {
  uint8_t data[100];
  for (int i = 0; i < 100; ++i) data[i] = static_cast<uint8_t>(i * 7 + 1);
  const size_t lengths[] = {0, 55, 56, 63, 64, 65, 100};
  for (size_t n : lengths) {
    Sha256 h;
    h.update(data, n / 3);  // in three pieces
    h.update(data + n / 3, n / 3);
    h.update(data + 2 * (n / 3), n - 2 * (n / 3));
    uint8_t digest[Sha256::kDigest];
    h.finish(digest);
    char label[32];
    snprintf(label, sizeof label, "sha256 %zu", n);
    print_hex(label, digest);
  }
  const char* jefe = "what do ya want for nothing?";
  const Bytes message[] = {{reinterpret_cast<const uint8_t*>(jefe), strlen(jefe)}};
  uint8_t mac[Sha256::kDigest];
  hmac_sha256(reinterpret_cast<const uint8_t*>("Jefe"), 4, message, 1, mac);
  print_hex("hmac short", mac);
  uint8_t long_key[131];
  memset(long_key, 0xAA, sizeof long_key);
  hmac_sha256(long_key, sizeof long_key, message, 1, mac);
  print_hex("hmac long", mac);
}

void check_page_ring() {
  RamFlash flash;
  PageRing ring(flash, 4);
  uint8_t record[100], out[100];
  check(!ring.read(out, sizeof out), "an erased ring holds nothing");
  for (uint8_t i = 1; i <= 10; ++i) {  // around the ring twice and more
    memset(record, i, sizeof record);
    check(ring.write(record, sizeof record), "a write lands");
    PageRing fresh(flash, 4);  // as at the next boot
    check(fresh.read(out, sizeof out) && out[0] == i && out[99] == i, "the newest is read");
  }
  memset(record, 11, sizeof record);
  flash.tear_at = flash.programs;
  check(!ring.write(record, sizeof record), "a torn write is not taken");
  flash.tear_at = -1;
  PageRing after_cut(flash, 4);
  check(after_cut.read(out, sizeof out) && out[0] == 10, "a torn page leaves the one before it");
  memset(record, 12, sizeof record);
  check(after_cut.write(record, sizeof record), "the next write lands");
  PageRing again(flash, 4);
  check(again.read(out, sizeof out) && out[0] == 12, "and is the newest");
  flash.refuse = true;
  check(!again.write(record, sizeof record), "a refused program is a failed write");
  uint8_t big[1100] = {};
  check(!again.write(big, sizeof big), "a record larger than the ring is refused");
  flash.refuse = false;
  // A record across pages (the committed set with its curve tables: ~2 KB): a slot
  // of 3 pages, a ring of 12 holds 4; a cut tearing the slot's middle page, or one
  // before its last page is written, leaves the slot before it.
  RamFlash pages;
  uint8_t wide[600], wide_out[600];
  PageRing wide_ring(pages, 12);
  for (uint8_t i = 1; i <= 9; ++i) {
    for (size_t k = 0; k < sizeof wide; ++k) wide[k] = static_cast<uint8_t>(i + k);
    check(wide_ring.write(wide, sizeof wide), "a record of three pages lands");
    PageRing fresh(pages, 12);
    check(fresh.read(wide_out, sizeof wide_out) && memcmp(wide, wide_out, sizeof wide) == 0,
          "and reads back whole from its three pages");
  }
  for (int torn = 0; torn < 3; ++torn) {
    PageRing ring_now(pages, 12);
    memset(wide, 0x40 + torn, sizeof wide);
    pages.tear_at = pages.programs + torn;
    check(!ring_now.write(wide, sizeof wide), "a write torn on any of its pages is not taken");
    pages.tear_at = -1;
    PageRing after(pages, 12);
    check(after.read(wide_out, sizeof wide_out) && wide_out[0] == static_cast<uint8_t>(9),
          "a torn slot leaves the last whole record");
  }
  puts("ok the_page_ring_keeps_the_newest_whole_record");
}

// The checksum and the framing against published answers (the same as the Python
// side's tests/device/test_protocol.py): CRC-16/CCITT-FALSE's check value, and COBS
// with zeros at the start and the end and runs of 254 non-zero bytes.
void check_known_answers() {
  const uint8_t digits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  check(crc16_ccitt_false(digits, sizeof digits) == 0x29B1, "CRC-16 of 123456789 is 0x29B1");
  const uint8_t letter = 'A';
  check(crc16_ccitt_false(&letter, 1) == 0xB915, "CRC-16 of 'A' is 0xB915");

  uint8_t in[300], out[310], back[300];
  const uint8_t edges[] = {0x00, 0x11, 0x00};
  const uint8_t edges_cobs[] = {0x01, 0x02, 0x11, 0x01};
  check(cobs::encode(edges, 3, out) == 4 && memcmp(out, edges_cobs, 4) == 0,
        "COBS 00 11 00 is 01 02 11 01");
  const uint8_t mid[] = {0x11, 0x22, 0x00, 0x33};
  const uint8_t mid_cobs[] = {0x03, 0x11, 0x22, 0x02, 0x33};
  check(cobs::encode(mid, 4, out) == 5 && memcmp(out, mid_cobs, 5) == 0,
        "COBS 11 22 00 33 is 03 11 22 02 33");
  for (int i = 0; i < 255; ++i) in[i] = static_cast<uint8_t>(i + 1);  // 01 .. FF
  size_t n = cobs::encode(in, 255, out);  // a full block (FF), then 02 FF
  check(n == 257 && out[0] == 0xFF && memcmp(out + 1, in, 254) == 0 && out[255] == 0x02 &&
        out[256] == 0xFF, "COBS of 01..FF is FF 01..FE 02 FF");
  n = cobs::encode(in, 254, out);  // 01 .. FE then the end: closed by an empty block
  check(n == 256 && out[0] == 0xFF && out[255] == 0x01, "COBS of 01..FE is FF 01..FE 01");
  check(cobs::decode(out, 255, back, sizeof back) == 254 && memcmp(back, in, 254) == 0,
        "the form without the closing 01 decodes the same");
  in[0] = 0x00;  // 00 01 .. FE: a zero first, then a full block
  n = cobs::encode(in, 255, out);
  check(n == 257 && out[0] == 0x01 && out[1] == 0xFF && out[256] == 0x01,
        "COBS of 00 01..FE is 01 FF 01..FE 01");
  check(cobs::decode(out, n, back, sizeof back) == 255 && memcmp(back, in, 255) == 0,
        "and decodes back");
  const uint8_t zero_code[] = {0x02, 0x00};
  check(cobs::decode(zero_code, 2, back, sizeof back) == 0, "a zero inside a block is refused");
  puts("ok crc16_and_cobs_known_answers");
}

}  // namespace

int main() {
  print_digests();
  check_known_answers();
  check_page_ring();
  check_setup_link();

  uint32_t steps;
  double t;

  check(fly(study(), steps, t) == ReferenceModel::Outcome::kLanded, "the study's set lands");
  puts("ok rm_lands");

  RmParams runaway = study();
  runaway.mass_kg = 1e4, runaway.fuel_mass_kg = 9999.0;
  static const double kRunawayTimes[2] = {0.0, 600.0}, kRunawayThrust[2] = {1e7, 1e7};
  runaway.thrust_time_s = kRunawayTimes, runaway.thrust_n = kRunawayThrust;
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
    commit(dev, DeviceTest::staged_crc(dev), now);  // a retry (its answer was lost)
    check(!dev.checking() && sink.last_body[0] ==
          static_cast<uint8_t>(proto::CommitStatus::kFlightNotFinite), "answered again at once");
    printf("ok commit_refuses_a_flight_that_is_not_finite polls=%d\n", polls);
  }

  {  // a subnormal staged value (PARAM_SET refuses one; COMMIT checks again)
    RecordingSink sink;
    Device dev("test", "guards", sink);
    DeviceTest::stage(dev, proto::kWindMps, DBL_MIN / 4);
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
    DeviceTest::activate(dev, proto::kThrustN + 1, 1e7);
    DeviceTest::activate(dev, proto::kThrustTimeS + 1, 600.0);
    const StartBody fast(proto::StartMode::kFast);
    send(dev, MsgType::kStart, 11, fast.bytes, sizeof fast.bytes, now);
    int frames = 0;
    while (dev.streaming() && frames < 1000000) dev.poll(now += 1000), frames = sink.frames;
    check(!dev.streaming(), "the stream ends");
    check(sink.last_type == static_cast<uint8_t>(MsgType::kEnd), "with END");
    check(sink.last_body[20] == static_cast<uint8_t>(proto::EndStatus::kTooLong), "too_long");
    printf("ok stream_ends_too_long frames=%d\n", sink.frames);

    // A link that stops taking bytes: the stream is dropped at the first lost
    // sample, counted, and the next request is answered.
    const int restored[] = {proto::kMassKg, proto::kFuelMassKg, proto::kThrustN,
                            proto::kThrustN + 1, proto::kThrustTimeS + 1};
    for (int i : restored) {
      DeviceTest::activate(dev, i, proto::kParams[i].default_value);
    }
    send(dev, MsgType::kStart, 12, fast.bytes, sizeof fast.bytes, now);
    check(dev.streaming(), "a second stream starts");
    sink.refuse = true;
    dev.poll(now += 1000);
    check(!dev.streaming() && DeviceTest::streams_dropped(dev) == 1, "a stalled link drops it");
    sink.refuse = false;
    static const uint8_t kStatusNonce[16] = {};
    send(dev, MsgType::kStatus, 13, kStatusNonce, sizeof kStatusNonce, now);
    check(sink.last_type == static_cast<uint8_t>(MsgType::kStatusReply), "the next is answered");
    puts("ok a_stalled_link_drops_the_stream");
  }
  {  // A set is known by its values: one under the active CRC32 is another set.
    RecordingSink sink;
    Device dev("test", "guards", sink);
    commit(dev, DeviceTest::staged_crc(dev), 0);  // the study's rocket
    uint64_t now = finish_check(dev, 0);
    const uint32_t active = dev.active_crc32();
    check(dev.configured() && dev.activations() == 1, "the defaults are activation 1");
    DeviceTest::stage(dev, proto::kMassKg, 40.0);  // another rocket, under the same CRC32
    DeviceTest::stage(dev, proto::kLaunchSpeedMps, 15.0);
    forge_staged_crc(dev, proto::kGroundPressureHpa, active);
    commit(dev, active, now);
    check(dev.checking(), "the forged set is flown, not taken for the active one");
    now = finish_check(dev, now);
    check(dev.active_crc32() == active && dev.activations() == 2, "it is activation 2");
    check(DeviceTest::active(dev, proto::kMassKg) == 40.0, "the unit flies the forged set");
    puts("ok a_set_under_the_active_crc32_is_activated");

    // A refused flight is remembered by its digest: a set forged under its CRC32 is
    // flown, not answered with the refusal.
    DeviceTest::stage(dev, proto::kMassKg, proto::kParams[proto::kMassKg].default_value);
    DeviceTest::stage(dev, proto::kLaunchSpeedMps, 1e-300);  // its flight is not finite
    commit(dev, DeviceTest::staged_crc(dev), now);
    const uint32_t refused = DeviceTest::staged_crc(dev);
    now = finish_check(dev, now);
    check(sink.last_body[0] == static_cast<uint8_t>(proto::CommitStatus::kFlightNotFinite),
          "the set is refused");
    DeviceTest::stage(dev, proto::kLaunchSpeedMps, proto::kParams[proto::kLaunchSpeedMps].default_value);
    forge_staged_crc(dev, proto::kGroundPressureHpa, refused);
    commit(dev, refused, now);
    check(dev.checking(), "a set under a refused set's CRC32 is flown");
    finish_check(dev, now);
    check(sink.last_body[0] == static_cast<uint8_t>(proto::CommitStatus::kOk) &&
          dev.activations() == 3 && dev.active_crc32() == refused, "and activated");
    puts("ok a_set_under_a_refused_crc32_is_flown");
  }
  check_sessions();
  return 0;
}
