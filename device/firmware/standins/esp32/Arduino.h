// Stand-in for arduino-esp32 3.x's Arduino.h: only what esp32/esp32.ino uses.
// Declarations only, each beside the upstream file it must match.
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>

void delay(uint32_t ms);  // cores/esp32/esp32-hal.h

#define SOC_DAC_SUPPORTED 1  // ESP-IDF components/soc/esp32/include/soc/soc_caps.h
void dacWrite(uint8_t pin, uint8_t value);  // cores/esp32/esp32-hal-dac.h

// cores/esp32/HardwareSerial.h (the sketch calls begin(baud) only: the trailing
// parameters' defaults are 3.x's)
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
extern HardwareSerial Serial;  // cores/esp32/HardwareSerial.h
