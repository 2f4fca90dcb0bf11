// QEMU mps2-an385 build of the firmware: the Due's Cortex-M3, soft-float, the
// portable core on CMSDK UART0 (QEMU connects it to a TCP chardev). A UART has no
// connections: the host's SESSION message starts a session (as on the Due).
#include "../core/device.h"
#include "board.h"

#ifndef OCS_FIRMWARE_VERSION
#define OCS_FIRMWARE_VERSION "0.1.0"
#endif

namespace {

// Bounded like every build's writes (kWriteTimeoutS per frame): QEMU holds TX full
// while its chardev cannot pass the bytes on (a client that stopped reading). A
// frame cut short makes the next write start with a 0x00 (the host resyncs there).
class UartSink : public ocs::Sink {
 public:
  bool write(const uint8_t* data, size_t n) override {
    const uint64_t deadline =
        board::now_us() + static_cast<uint64_t>(ocs::proto::model::kWriteTimeoutS * 1e6);
    size_t written = 0;
    if (cut_) {
      static const uint8_t delimiter = 0;
      if (!board::uart_write(&delimiter, 1, deadline, written)) return false;
      cut_ = false;
    }
    const bool ok = board::uart_write(data, n, deadline, written);
    if (!ok && written > 0) cut_ = true;
    return ok;
  }

 private:
  bool cut_ = false;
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
