// Stand-in for arduino-esp32 3.x's Arduino.h: only what esp32/esp32.ino uses.
// Declarations only (esp32-hal.h, HardwareSerial.h).
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>

void delay(uint32_t ms);

class HardwareSerial {
 public:
  void begin(unsigned long baud, uint32_t config = 0x800001c, int8_t rxPin = -1,
             int8_t txPin = -1, bool invert = false, unsigned long timeout_ms = 20000UL,
             uint8_t rxfifo_full_thrhd = 120);
  int available(void);
  int availableForWrite(void);
  size_t read(uint8_t* buffer, size_t size);
  size_t write(const uint8_t* buffer, size_t size);
};
extern HardwareSerial Serial;
