// Arduino Due (SAM3X8E, Cortex-M3, 84 MHz): the portable core on USB serial.
// Thin glue only: bytes in, bytes out, a microsecond clock. The core lives in
// src/core (a link to ../core), which the Arduino build compiles with the sketch.
//
// Not built in this repository's CI: the Arduino SAM core downloads at run time.
// The QEMU mps2-an385 build (../qemu) runs the same core on the same CPU core.
#include "src/core/device.h"

// SerialUSB: the native USB port (no baud rate, full speed). Serial: the
// programming port through the 16U2 bridge, 115200 baud.
#define OCS_PORT SerialUSB

namespace {

class PortSink : public ocs::Sink {
 public:
  bool write(const uint8_t* data, size_t n) override { return OCS_PORT.write(data, n) == n; }
};

PortSink sink;
ocs::Device device("0.1.0", "arduino-due", sink);

// micros() wraps every 71.6 minutes; the core wants a monotonic 64-bit clock.
uint64_t now_us() {
  static uint32_t last = 0;
  static uint64_t high = 0;
  const uint32_t now = micros();
  if (now < last) high += 1ull << 32;
  last = now;
  return high | now;
}

}  // namespace

void setup() { OCS_PORT.begin(115200); }

void loop() {
  while (OCS_PORT.available() > 0) {
    const uint8_t byte = static_cast<uint8_t>(OCS_PORT.read());
    device.feed(&byte, 1, now_us());
  }
  device.poll(now_us());
}
