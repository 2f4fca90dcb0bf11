// ESP32: its own WiFi access point, the portable core on a TCP server at port 3333.
// Thin glue only. The core lives in src/core (a link to ../core).
//
// Sessions as the host build's TCP transport (../host, `--tcp`), which this
// mirrors: one connection holds the unit, its stream ends with it; a second one
// meanwhile is a guest (HELLO and STATUS answered, anything else NAK busy); a
// holder silent for kIdleTimeoutS while nothing runs is closed; every write waits
// at most kWriteTimeoutS. A task watchdog resets the board if loop() hangs.
//
// Not built in this repository's CI: the Arduino ESP32 core downloads at run time.
#include <WiFi.h>
#include <esp_task_wdt.h>
#include <esp_timer.h>
#include <lwip/sockets.h>

#include "src/core/device.h"

namespace {

const char* kSsid = "OCS-Bench";
const char* kPassword = "change-me-before-use";  // WPA2 needs 8+ characters (#11: pairing)
constexpr uint16_t kPort = 3333;
constexpr uint64_t kWriteTimeoutUs =
    static_cast<uint64_t>(ocs::proto::model::kWriteTimeoutS * 1e6);
constexpr uint64_t kIdleTimeoutUs = static_cast<uint64_t>(ocs::proto::model::kIdleTimeoutS * 1e6);
constexpr uint64_t kGuestTimeoutUs =
    static_cast<uint64_t>(ocs::proto::model::kGuestTimeoutS * 1e6);
constexpr uint32_t kWatchdogMs = 3000;

uint64_t now_us() { return static_cast<uint64_t>(esp_timer_get_time()); }

// WiFiClient::write retries for up to ~10 s and may leave part of a frame: write
// on the socket itself, without blocking, waiting for room with select() until
// the frame's deadline. A frame cut short marks the link; the next write starts
// with a 0x00 so that the host resynchronises there.
class SocketSink : public ocs::Sink {
 public:
  WiFiClient* client = nullptr;

  bool write(const uint8_t* data, size_t n) override {
    if (client == nullptr || !client->connected()) return false;
    const uint64_t deadline = now_us() + kWriteTimeoutUs;
    size_t done = 0;
    if (cut_) {
      static const uint8_t delimiter = 0;
      if (!put(&delimiter, 1, deadline, done)) return false;
      cut_ = false;
      done = 0;
    }
    const bool ok = put(data, n, deadline, done);
    if (!ok && done > 0) cut_ = true;
    return ok;
  }
  void reset() { cut_ = false; }

 private:
  bool put(const uint8_t* data, size_t n, uint64_t deadline, size_t& done) {
    const int fd = client->fd();
    while (done < n) {
      const int w = ::send(fd, data + done, n - done, MSG_DONTWAIT);
      if (w > 0) {
        done += static_cast<size_t>(w);
        continue;
      }
      if (w < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
      const uint64_t now = now_us();
      if (now >= deadline) return false;  // the host stopped reading: the frame is lost
      fd_set writable;
      FD_ZERO(&writable);
      FD_SET(fd, &writable);
      const uint64_t wait = deadline - now < 10000 ? deadline - now : 10000;  // feed the dog
      timeval tv{0, static_cast<long>(wait)};
      select(fd + 1, nullptr, &writable, nullptr, &tv);
      esp_task_wdt_reset();
    }
    return true;
  }
  bool cut_ = false;
};

WiFiServer server(kPort);
WiFiClient holder;
WiFiClient guest;
SocketSink sink;
SocketSink guest_sink;
ocs::FrameBuffer guest_rx;
bool guest_refused = false;
uint64_t guest_deadline_us = 0;
uint64_t active_us = 0;
ocs::Device device("0.2.0", "esp32", sink);

void drop_guest() {
  guest.stop();
  guest_sink.client = nullptr;
}

void take(WiFiClient& incoming) {
  incoming.setNoDelay(true);  // else each reply waits for Nagle: 50-100 ms round trips
  if (!holder.connected()) {
    holder.stop();
    holder = incoming;
    sink.client = &holder;
    sink.reset();
    device.reset_link();  // a new holder never inherits a half frame or a stream
    active_us = now_us();
  } else if (!guest.connected()) {
    guest = incoming;
    guest_sink.client = &guest;
    guest_sink.reset();
    guest_rx.clear();
    guest_refused = false;
    guest_deadline_us = now_us() + kGuestTimeoutUs;
  } else {
    incoming.stop();  // one guest at a time
  }
}

}  // namespace

void setup() {
  esp_task_wdt_config_t wdt = {};
  wdt.timeout_ms = kWatchdogMs;
  wdt.trigger_panic = true;  // reset, not a log line
  esp_task_wdt_reconfigure(&wdt);
  esp_task_wdt_add(nullptr);  // this (the loop) task
  WiFi.softAP(kSsid, kPassword);  // the launcher's laptop joins this network
  server.begin();
  server.setNoDelay(true);
}

void loop() {
  esp_task_wdt_reset();
  WiFiClient incoming = server.accept();
  if (incoming) take(incoming);

  uint8_t buf[128];
  if (holder) {
    if (!holder.connected()) {
      holder.stop();
      sink.client = nullptr;
      device.reset_link();  // a stream belongs to its connection: it ends with it
    }
    while (holder.connected() && holder.available() > 0) {
      const int n = holder.read(buf, sizeof buf);
      if (n <= 0) break;
      device.feed(buf, static_cast<size_t>(n), now_us());
      active_us = now_us();
    }
  }
  if (guest) {
    while (guest.connected() && guest.available() > 0 && !guest_refused) {
      const int n = guest.read(buf, sizeof buf);
      if (n <= 0) break;
      if (device.serve_guest(guest_rx, buf, static_cast<size_t>(n), guest_sink) > 0) {
        guest_refused = true;
      }
    }
    if (!guest.connected() || now_us() >= guest_deadline_us) drop_guest();
  }
  device.poll(now_us());
  if (device.busy()) {
    active_us = now_us();
  } else if (holder.connected() && now_us() - active_us > kIdleTimeoutUs) {
    holder.stop();  // a peer that vanished without closing cannot hold the unit
    sink.client = nullptr;
    device.reset_link();
  }
  if (!device.busy()) delay(1);  // yield to the WiFi and idle tasks (single-core chips)
}
