// ESP32: its own WiFi access point, the portable core on a TCP server at port 3333.
// Thin glue only. The core lives in src/core (a link to ../core).
//
// Not built in this repository's CI: the Arduino ESP32 core downloads at run time.
// The host build's TCP transport (../host, `--tcp`) serves the same core the same way.
#include <WiFi.h>
#include <esp_timer.h>

#include "src/core/device.h"

namespace {

const char* kSsid = "OCS-Bench";
const char* kPassword = "change-me-before-use";  // WPA2 needs 8+ characters
constexpr uint16_t kPort = 3333;

WiFiServer server(kPort);
WiFiClient client;

class ClientSink : public ocs::Sink {
 public:
  bool write(const uint8_t* data, size_t n) override {
    return client && client.connected() && client.write(data, n) == n;
  }
};

ClientSink sink;
ocs::Device device("0.1.0", "esp32", sink);

uint64_t now_us() { return static_cast<uint64_t>(esp_timer_get_time()); }

}  // namespace

void setup() {
  WiFi.softAP(kSsid, kPassword);  // the launcher's laptop joins this network
  server.begin();
  server.setNoDelay(true);
}

void loop() {
  WiFiClient incoming = server.available();
  if (incoming) {
    client.stop();
    client = incoming;
    client.setNoDelay(true);  // else each reply waits for Nagle: 50-100 ms round trips
    device.reset_link();      // a new client never inherits a half-received frame
  }
  uint8_t buf[128];
  while (client && client.connected() && client.available() > 0) {
    const int n = client.read(buf, sizeof buf);
    if (n <= 0) break;
    device.feed(buf, static_cast<size_t>(n), now_us());
  }
  device.poll(now_us());
}
