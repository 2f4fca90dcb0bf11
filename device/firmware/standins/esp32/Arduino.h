// Stand-in for arduino-esp32 3.x's Arduino.h: only what esp32/esp32.ino uses.
// Declarations only (esp32-hal.h, esp32-hal-dac.h, soc/soc_caps.h, HardwareSerial.h).
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>

void delay(uint32_t ms);

#define SOC_DAC_SUPPORTED 1  // soc/soc_caps.h of the classic ESP32
void dacWrite(uint8_t pin, uint8_t value);  // esp32-hal-dac.h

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
