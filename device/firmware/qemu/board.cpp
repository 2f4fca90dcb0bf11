#include "board.h"

namespace {

struct CmsdkUart {
  volatile uint32_t data, state, ctrl, intstatus, bauddiv;
};
CmsdkUart* const uart0 = reinterpret_cast<CmsdkUart*>(0x40004000u);
constexpr uint32_t kTxFull = 1u << 0, kRxFull = 1u << 1;
constexpr uint32_t kTxEnable = 1u << 0, kRxEnable = 1u << 1;

struct SysTickRegs {
  volatile uint32_t csr, rvr, cvr, calib;
};
SysTickRegs* const systick = reinterpret_cast<SysTickRegs*>(0xE000E010u);
constexpr uint32_t kCpuHz = 25000000u;  // the AN385 system clock
constexpr uint32_t kTicksPerMs = kCpuHz / 1000u;

volatile uint32_t* const icsr = reinterpret_cast<volatile uint32_t*>(0xE000ED04u);
constexpr uint32_t kPendSysTick = 1u << 26;

volatile uint64_t g_ms = 0;

}  // namespace

extern "C" void SysTick_Handler(void) { g_ms = g_ms + 1; }

namespace board {

void init() {
  uart0->bauddiv = 16;
  uart0->ctrl = kTxEnable | kRxEnable;
  systick->rvr = kTicksPerMs - 1;
  systick->cvr = 0;
  systick->csr = 0x7;  // processor clock, interrupt, enable
  while (systick->cvr == 0) {
    // The first reload from 0 raises no interrupt: wait for it so that now_us()
    // never reads the initial 0 as the end of a millisecond.
  }
}

uint64_t now_us() {
  // The counter may have wrapped with its interrupt still pending: then the
  // millisecond count is one behind the counter. Read until the pair is consistent.
  uint64_t ms;
  uint32_t cvr, pending;
  for (;;) {
    ms = g_ms;
    pending = *icsr & kPendSysTick;
    cvr = systick->cvr;
    if (ms == g_ms && pending == (*icsr & kPendSysTick)) break;
  }
  if (pending) ms += 1;
  const uint32_t elapsed = (kTicksPerMs - 1u) - cvr;
  return ms * 1000u + elapsed / (kCpuHz / 1000000u);
}

bool uart_read(uint8_t& b) {
  if (!(uart0->state & kRxFull)) return false;
  b = static_cast<uint8_t>(uart0->data);
  return true;
}

void uart_wait_writable(uint32_t max_us) {
  const uint64_t deadline = now_us() + max_us;
  while ((uart0->state & kTxFull) && now_us() < deadline) {
  }
}

bool uart_write(const uint8_t* data, size_t n, uint64_t deadline_us, size_t& written) {
  for (written = 0; written < n; ++written) {
    while (uart0->state & kTxFull) {
      if (now_us() >= deadline_us) return false;  // nobody takes the bytes: give up
    }
    uart0->data = data[written];
  }
  return true;
}

namespace semihost {
namespace {

enum : int { kOpen = 0x01, kClose = 0x02, kWrite = 0x05, kRead = 0x06, kFlen = 0x0C,
             kRename = 0x0F, kCmdline = 0x15 };
enum : int { kModeReadBinary = 1, kModeWriteBinary = 5 };

int call(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

int length(const char* s) {
  int n = 0;
  while (s[n]) ++n;
  return n;
}

int open(const char* name, int mode) {
  const uint32_t args[3] = {reinterpret_cast<uint32_t>(name), static_cast<uint32_t>(mode),
                            static_cast<uint32_t>(length(name))};
  return call(kOpen, args);
}

void close(int handle) {
  const uint32_t args[1] = {static_cast<uint32_t>(handle)};
  call(kClose, args);
}

}  // namespace

bool cmdline(char* buf, size_t size) {
  uint32_t args[2] = {reinterpret_cast<uint32_t>(buf), static_cast<uint32_t>(size)};
  if (call(kCmdline, args) != 0) return false;
  buf[args[1] < size ? args[1] : size - 1] = 0;
  return true;
}

bool read_file(const char* name, uint8_t* data, size_t n) {  // false: no such file
  const int handle = open(name, kModeReadBinary);
  if (handle < 0) return false;
  const uint32_t flen[1] = {static_cast<uint32_t>(handle)};
  const uint32_t args[3] = {static_cast<uint32_t>(handle), reinterpret_cast<uint32_t>(data),
                            static_cast<uint32_t>(n)};
  const bool whole = call(kFlen, flen) == static_cast<int>(n) && call(kRead, args) == 0;
  close(handle);
  if (!whole) {
    for (size_t i = 0; i < n; ++i) data[i] = 0;  // there, but not a record: discarded
  }
  return true;
}

bool write_file(const char* name, const char* tmp, const uint8_t* data, size_t n) {
  const int handle = open(tmp, kModeWriteBinary);
  if (handle < 0) return false;
  const uint32_t args[3] = {static_cast<uint32_t>(handle), reinterpret_cast<uint32_t>(data),
                            static_cast<uint32_t>(n)};
  const bool written = call(kWrite, args) == 0;  // (it returns the bytes NOT written)
  close(handle);
  const uint32_t rename[4] = {reinterpret_cast<uint32_t>(tmp), static_cast<uint32_t>(length(tmp)),
                              reinterpret_cast<uint32_t>(name), static_cast<uint32_t>(length(name))};
  return written && call(kRename, rename) == 0;
}

}  // namespace semihost

}  // namespace board
