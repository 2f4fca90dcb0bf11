// QEMU mps2-an385 build of the firmware: the Due's Cortex-M3, soft-float, the
// portable core on CMSDK UART0 (QEMU connects it to a TCP chardev).
#include "../core/device.h"
#include "board.h"

#ifndef OCS_FIRMWARE_VERSION
#define OCS_FIRMWARE_VERSION "0.1.0"
#endif

namespace {

class UartSink : public ocs::Sink {
 public:
  bool write(const uint8_t* data, size_t n) override {
    board::uart_write(data, n);
    return true;
  }
};

UartSink sink;
ocs::Device device(OCS_FIRMWARE_VERSION, "qemu-mps2-an385", sink);

}  // namespace

int main() {
  board::init();
  for (;;) {
    uint8_t byte;
    while (board::uart_read(byte)) device.feed(&byte, 1, board::now_us());
    device.poll(board::now_us());
  }
}
