// QEMU mps2-an385 build of the firmware: the Due's Cortex-M3, soft-float, the
// portable core on CMSDK UART0 (QEMU connects it to a TCP chardev). A UART has no
// connections: the host's SESSION message starts a session (as on the Due).
#include "ocs/device.h"
#include "ocs/link.h"
#include "board.h"

#ifndef OCS_FIRMWARE_VERSION
#define OCS_FIRMWARE_VERSION "0.2.0"
#endif

namespace {

// QEMU holds TX full while its chardev cannot pass the bytes on (a client that
// stopped reading): the sink's bounded wait (kWriteTimeoutS a frame) gives up then.
class UartChannel : public ocs::Channel {
 public:
  long read_some(uint8_t* buf, size_t n) override {
    size_t i = 0;
    while (i < n && board::uart_read(buf[i])) ++i;
    return static_cast<long>(i);
  }
  long write_some(const uint8_t* data, size_t n) override {
    size_t written = 0;
    board::uart_write(data, n, board::now_us(), written);  // what fits now
    return static_cast<long>(written);  // (a UART is never closed)
  }
  void wait_writable(uint32_t max_us) override { board::uart_wait_writable(max_us); }
};

uint64_t now_us() { return board::now_us(); }

// mps2-an385 has no emulated flash: the unit's flash is a file in QEMU's working
// directory, through semihosting, named by `-append "--storage NAME"`.
class SemihostStorage : public ocs::Storage {
 public:
  char name[96] = {};
  char tmp[100] = {};
  bool read(uint8_t* data, size_t n) override { return board::semihost::read_file(name, data, n); }
  bool write(const uint8_t* data, size_t n) override {
    return board::semihost::write_file(name, tmp, data, n);
  }
};

// "--storage NAME" in the command line: NAME, or false.
bool storage_name(char* out, size_t size) {
  char line[512];  // the kernel path comes first
  if (!board::semihost::cmdline(line, sizeof line)) return false;
  const char* key = "--storage ";
  for (const char* p = line; *p; ++p) {
    size_t k = 0;
    while (key[k] && p[k] == key[k]) ++k;
    if (key[k]) continue;
    size_t i = 0;
    for (p += k; *p && *p != ' ' && i + 5 < size; ++p) out[i++] = *p;
    out[i] = 0;
    return i > 0;
  }
  return false;
}

SemihostStorage storage;

UartChannel uart;
ocs::ChannelSink sink(now_us, static_cast<uint64_t>(ocs::proto::model::kWriteTimeoutS * 1e6));
ocs::Device device(OCS_FIRMWARE_VERSION, "qemu-mps2-an385", sink);

}  // namespace

int main() {
  board::init();
  sink.attach(&uart);
  if (storage_name(storage.name, sizeof storage.name)) {
    size_t i = 0;
    for (; storage.name[i]; ++i) storage.tmp[i] = storage.name[i];
    const char* suffix = ".tmp";
    for (size_t k = 0; suffix[k]; ++k) storage.tmp[i++] = suffix[k];
    storage.tmp[i] = 0;
    device.boot_from(storage);
  }
  uint8_t buf[64];  // at most this much per pass, then poll(): a flood cannot starve it
  for (;;) {
    const long n = uart.read_some(buf, sizeof buf);
    if (n > 0) device.feed(buf, static_cast<size_t>(n), board::now_us());
    device.poll(board::now_us());
  }
}
