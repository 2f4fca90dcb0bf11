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

}  // namespace board
