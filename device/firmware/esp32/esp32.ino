// ESP32: its own WiFi access point, the portable core on a TCP server at port 3333.
// Thin glue only: the core lives in src/core (a link to ../core), the sessions too
// (core/link.h, the same code the host build's --tcp runs and the tests drive):
// one connection holds the unit and its stream ends with it; a second one is a
// guest (HELLO and STATUS answered, never waited on, anything else NAK busy); a
// holder silent for kIdleTimeoutS while nothing runs is closed; every write waits
// at most kWriteTimeoutS. A task watchdog resets the board if loop() hangs.
//
// Not built in this repository's CI: the Arduino ESP32 core downloads at run time.
#include <ESPmDNS.h>
#include <WiFi.h>
#include <esp_task_wdt.h>
#include <esp_timer.h>
#include <lwip/sockets.h>

#include "src/core/device.h"
#include "src/core/link.h"

namespace {

const char* kSsid = "OCS-Bench";
const char* kPassword = "change-me-before-use";  // WPA2 needs 8+ characters (#11: pairing)
constexpr uint16_t kPort = 3333;
constexpr uint32_t kWatchdogMs = 3000;

uint64_t now_us() { return static_cast<uint64_t>(esp_timer_get_time()); }

// One accepted connection. WiFiClient::write retries for up to ~10 s and may leave
// part of a frame, so writes go to the socket itself without blocking (the sink
// waits, bounded, in wait_writable).
class WifiChannel : public ocs::Channel {
 public:
  WiFiClient client;
  bool in_use = false;

  long read_some(uint8_t* buf, size_t n) override {
    const int waiting = client.available();
    if (waiting <= 0) return client.connected() ? 0 : -1;
    const int r = client.read(buf, n < static_cast<size_t>(waiting) ? n : waiting);
    return r > 0 ? r : 0;
  }
  size_t write_some(const uint8_t* data, size_t n) override {
    const int w = ::send(client.fd(), data, n, MSG_DONTWAIT);
    return w > 0 ? static_cast<size_t>(w) : 0;
  }
  void wait_writable(uint32_t max_us) override {
    const int fd = client.fd();
    fd_set writable;
    FD_ZERO(&writable);
    FD_SET(fd, &writable);
    timeval tv{0, static_cast<long>(max_us < 10000 ? max_us : 10000)};  // and feed the dog
    select(fd + 1, nullptr, &writable, nullptr, &tv);
    esp_task_wdt_reset();
  }
  void shutdown_write() override { ::shutdown(client.fd(), SHUT_WR); }
  void close() override {
    client.stop();
    in_use = false;
  }
};

WiFiServer server(kPort);
WifiChannel slots[2];  // the holder and a guest: never more at once
ocs::ChannelSink sink(now_us, static_cast<uint64_t>(ocs::proto::model::kWriteTimeoutS * 1e6));
ocs::ChannelSink guest_sink(now_us, 0);  // a guest is never waited on
ocs::Device device("0.2.0", "esp32", sink);
ocs::TcpSessions sessions(device, sink, guest_sink, now_us);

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
  // Found by `ocsbench device list` (mDNS, _ocsbench._tcp), not typed in.
  if (MDNS.begin("ocsbench")) {
    MDNS.addService("ocsbench", "tcp", kPort);
    MDNS.addServiceTxt("ocsbench", "tcp", "board", "esp32");
  }
}

void loop() {
  esp_task_wdt_reset();
  if (sessions.wants_connection() && server.hasClient()) {  // else they wait in the backlog
    WifiChannel& slot = slots[0].in_use ? slots[1] : slots[0];
    slot.client = server.accept();
    if (slot.client) {
      slot.client.setNoDelay(true);  // else each reply waits for Nagle: 50-100 ms round trips
      slot.in_use = true;
      sessions.connected(&slot);
    }
  }
  sessions.serve();
  if (!device.busy()) delay(1);  // yield to the WiFi and idle tasks (single-core chips)
}
