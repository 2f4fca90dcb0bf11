// Arduino Due (SAM3X8E, Cortex-M3, 84 MHz): the portable core on USB serial.
// Thin glue only: bytes in, bytes out, a microsecond clock, a watchdog. The core
// lives in src/core (a link to ../core), which the Arduino build compiles with the
// sketch. Sessions need nothing here: the host's SESSION message (with its leading
// delimiter) stops a departed host's stream and clears its half frame.
//
// Not built in this repository's CI: the Arduino SAM core downloads at run time.
// The QEMU mps2-an385 build (../qemu) runs the same core on the same CPU core,
// with the same bounded write.
#include "src/core/device.h"

// 1: SerialUSB, the native USB port (no baud rate, full speed). 0: Serial, the
// programming port through the 16U2 bridge at 115200 baud (opening it resets the
// board, see the README), whose writes go to the core's ring buffer.
#define OCS_NATIVE_USB 1
#if OCS_NATIVE_USB
#define OCS_PORT SerialUSB
#else
#define OCS_PORT Serial
#endif

namespace {

constexpr uint32_t kWriteTimeoutUs =
    static_cast<uint32_t>(ocs::proto::model::kWriteTimeoutS * 1e6);
constexpr uint32_t kWatchdogMs = 2000;  // loop() runs every few ms; a hang resets the board

// SerialUSB.write() spins in UDD_Send until the IN endpoint has a free bank
// (TXINI): a host that keeps DTR up and stops reading would hang the board there
// for ever. So wait for that bank here, up to kWriteTimeoutS, and give the frame
// up if it does not come (the core drops the stream and counts it). A frame is at
// most 2 x 56 bytes, one bank of the 512-byte endpoint, so UDD_Send then finds a
// free bank at once.
class PortSink : public ocs::Sink {
 public:
  bool write(const uint8_t* data, size_t n) override {
    const uint32_t start = micros();
#if OCS_NATIVE_USB
    if (!OCS_PORT.dtr()) return false;  // no host has the port open: lost, like a UART
    while (!(UOTGHS->UOTGHS_DEVEPTISR[CDC_TX] & UOTGHS_DEVEPTISR_TXINI)) {
      if (micros() - start >= kWriteTimeoutUs) return false;
      watchdogReset();
    }
#else
    while (OCS_PORT.availableForWrite() < static_cast<int>(n)) {  // the UART drains by itself
      if (micros() - start >= kWriteTimeoutUs) return false;
      watchdogReset();
    }
#endif
    return OCS_PORT.write(data, n) == n;
  }
};

PortSink sink;
ocs::Device device("0.2.0", "arduino-due", sink);

// micros() wraps every 71.6 minutes; the core wants a monotonic 64-bit clock.
// The difference of two readings is right across a wrap (unsigned arithmetic),
// and a reading that steps backwards without a wrap costs nothing.
uint64_t now_us() {
  static uint32_t last = 0;
  static uint64_t total = 0;
  const uint32_t now = micros();
  total += static_cast<uint32_t>(now - last);
  last = now;
  return total;
}

}  // namespace

// The SAM core calls watchdogSetup() before setup(); its default disables the
// watchdog (WDT_MR can be written once after reset), so enabling it happens here.
void watchdogSetup() { watchdogEnable(kWatchdogMs); }

void setup() { OCS_PORT.begin(115200); }

void loop() {
  watchdogReset();
  uint8_t buf[64];
  int n;
  while ((n = OCS_PORT.available()) > 0) {
    n = OCS_PORT.readBytes(reinterpret_cast<char*>(buf), n < 64 ? n : 64);
    device.feed(buf, static_cast<size_t>(n), now_us());
  }
  device.poll(now_us());
}
