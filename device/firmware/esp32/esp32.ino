// ESP32: its own WiFi access point, the portable core on a TCP server at port 3333,
// and its USB serial port for setting it up. Thin glue only: the core and the
// sessions are in the Arduino library OcsCore (../OcsCore; ocs/link.h is the same
// code the host build's --tcp runs and the tests drive): one connection holds the
// unit and its stream ends with it; a second one is a guest (HELLO and STATUS
// answered, never waited on, anything else NAK busy); a holder silent for
// kIdleTimeoutS while nothing runs is closed; every write waits at most
// kWriteTimeoutS. A task watchdog resets the board if loop() hangs.
//
// No credentials in the source: the pairing key and the access point's name and
// password are set over the USB serial port (`ocsbench device pair`) and kept in
// NVS; the access point starts only once both are set, and on WiFi COMMIT and
// START are taken only signed with the key (PROTOCOL.md, "Pairing"). The committed
// set is kept in NVS too (PROTOCOL.md, "Storage").
//
// CI compiles this sketch against stand-in headers (../standins); the README gives
// the real build with the Arduino ESP32 core.
#include <ESPmDNS.h>
#include <Preferences.h>
#include <WiFi.h>
#include <errno.h>
#include <esp_random.h>
#include <esp_task_wdt.h>
#include <esp_timer.h>
#include <lwip/sockets.h>

#include <OcsCore.h>

namespace {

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
  long write_some(const uint8_t* data, size_t n) override {
    const int w = ::send(client.fd(), data, n, MSG_DONTWAIT);
    if (w >= 0) return w;
    // No room now, or closed (EPIPE, ECONNRESET): a dead socket is not waited on.
    return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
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

// The USB serial port (the board's USB-UART bridge, or the chip's own USB CDC):
// the setup link. Its writes go to the core's TX buffer, never more than it takes.
class SerialChannel : public ocs::Channel {
 public:
  long read_some(uint8_t* buf, size_t n) override {
    const int waiting = Serial.available();
    if (waiting <= 0) return 0;
    return static_cast<long>(Serial.read(buf, n < static_cast<size_t>(waiting) ? n : waiting));
  }
  long write_some(const uint8_t* data, size_t n) override {
    const int room = Serial.availableForWrite();
    if (room <= 0) return 0;
    return static_cast<long>(
        Serial.write(data, n < static_cast<size_t>(room) ? n : static_cast<size_t>(room)));
  }
  void wait_writable(uint32_t max_us) override {
    delay(max_us < 10000 ? 1 : 10);
    esp_task_wdt_reset();
  }
};

// One record per NVS key, written whole (NVS commits a blob atomically: a power
// cut leaves the old one or the new one).
class NvsStorage : public ocs::Storage {
 public:
  explicit NvsStorage(const char* key) : key_(key) {}
  bool read(uint8_t* data, size_t n) override {
    const size_t stored = nvs().getBytesLength(key_);
    if (stored == 0) return false;  // nothing stored
    if (stored != n || nvs().getBytes(key_, data, n) != n) memset(data, 0, n);  // discarded
    return true;
  }
  bool write(const uint8_t* data, size_t n) override { return nvs().putBytes(key_, data, n) == n; }

 private:
  static Preferences& nvs() {
    static Preferences prefs;
    static bool open = prefs.begin("ocsbench", false);
    (void)open;
    return prefs;
  }
  const char* key_;
};

void entropy(uint8_t* out, size_t n) { esp_fill_random(out, n); }

#if SOC_DAC_SUPPORTED
// f_m on GPIO25 (the classic ESP32's 8-bit DAC: the unit's 12-bit code, its top 8
// bits), as the Due's DAC0 does; chips without a DAC (S3, C3) have no analog output.
class Gpio25Dac : public ocs::AnalogOut {
 public:
  void put(uint16_t code) override { dacWrite(25, static_cast<uint8_t>(code >> 4)); }
};
Gpio25Dac dac;
#endif

WiFiServer server(kPort);
WifiChannel slots[2];  // the holder and a guest: never more at once
ocs::ChannelSink sink(now_us, static_cast<uint64_t>(ocs::proto::model::kWriteTimeoutS * 1e6));
ocs::ChannelSink guest_sink(now_us, 0);  // a guest is never waited on
ocs::Device device("0.2.0", "esp32", sink);
ocs::TcpSessions sessions(device, sink, guest_sink, now_us);
SerialChannel usb;
ocs::ChannelSink usb_sink(now_us, static_cast<uint64_t>(ocs::proto::model::kWriteTimeoutS * 1e6));
ocs::FrameBuffer usb_rx;
NvsStorage committed("committed");
NvsStorage pairing("pairing");
bool serving = false;  // the access point and the TCP server are up
uint32_t pairing_seen = 0;

// The access point once the unit is paired and its name and password are set;
// again with the new ones after a PAIR or WIFI over USB.
void serve_wifi() {
  const ocs::PairingRecord& p = device.pairing();
  if (serving) {
    sessions.end_all();
    MDNS.end();
    server.end();
    WiFi.softAPdisconnect(true);
    serving = false;
  }
  WiFi.persistent(false);  // the password stays in our record, not copied to the core's
  if (!p.paired || !p.wifi_set || !WiFi.softAP(p.ssid, p.password)) return;
  server.begin();
  server.setNoDelay(true);
  // Found by `ocsbench device list` (mDNS, _ocsbench._tcp), not typed in.
  if (MDNS.begin("ocsbench")) {
    // (their return types differ between 3.x releases: not relied on)
    MDNS.addService("ocsbench", "tcp", kPort);
    MDNS.addServiceTxt("ocsbench", "tcp", "board", "esp32");
  }
  serving = true;
}

}  // namespace

void setup() {
  esp_task_wdt_config_t wdt = {};
  wdt.timeout_ms = kWatchdogMs;
  wdt.trigger_panic = true;  // reset, not a log line
  // The core starts the task watchdog itself where its sdkconfig says so (then only a
  // reconfigure takes): else it is not running, and init starts it (both in ESP-IDF 5.x).
  if (esp_task_wdt_reconfigure(&wdt) == ESP_ERR_INVALID_STATE) esp_task_wdt_init(&wdt);
  esp_task_wdt_add(nullptr);  // this (the loop) task
  Serial.begin(115200);
  usb_sink.attach(&usb);
  device.set_entropy(entropy);
  device.set_link(ocs::LinkKind::kNetwork);  // the unit itself is served on WiFi
  device.boot_from(committed);
  device.pairing_from(pairing);
#if SOC_DAC_SUPPORTED
  device.set_analog(&dac);
#endif
  pairing_seen = device.pairing_changes();
  serve_wifi();
}

void loop() {
  esp_task_wdt_reset();
  uint8_t buf[64];  // the setup link: a bounded read per pass
  const long n = usb.read_some(buf, sizeof buf);
  if (n > 0) device.serve_setup(usb_rx, buf, static_cast<size_t>(n), usb_sink);
  if (device.pairing_changes() != pairing_seen) {
    pairing_seen = device.pairing_changes();
    serve_wifi();
  }
  if (serving && sessions.wants_connection() && server.hasClient()) {  // else: the backlog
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
