// Thin board glue for QEMU's mps2-an385: CMSDK APB UART0 and the SysTick clock.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace board {

void init();                 // UART0 at 0x40004000 on, SysTick at 1 kHz
uint64_t now_us();           // from SysTick: milliseconds counted + the current tick
bool uart_read(uint8_t& b);  // one received byte, if any
// Waits while TX is full, until deadline_us (board clock); false if it passed
// (`written` bytes went out).
bool uart_write(const uint8_t* data, size_t n, uint64_t deadline_us, size_t& written);
void uart_wait_writable(uint32_t max_us);  // until TX has room, at most max_us

// ARM semihosting (QEMU -semihosting-config enable=on, which the emulator always
// passes): the command line (-append) and files in QEMU's working directory.
namespace semihost {
bool cmdline(char* buf, size_t size);  // NUL-terminated
// false: no such file; a file that is not n bytes reads as zeros (it does not check)
bool read_file(const char* name, uint8_t* data, size_t n);
bool write_file(const char* name, const char* tmp, const uint8_t* data, size_t n);  // via rename
}  // namespace semihost

}  // namespace board
