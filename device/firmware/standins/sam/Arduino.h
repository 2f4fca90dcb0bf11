// Stand-in for ArduinoCore-sam's Arduino.h: only what due/due.ino uses, with the
// core's signatures (cores/arduino: wiring.h, watchdog.h, Stream.h, UARTClass.h,
// USB/USBAPI.h, USB/USBDesc.h; system/CMSIS: component_uotghs.h). Declarations only.
#pragma once
#include <stddef.h>
#include <stdint.h>

extern "C" {
uint32_t micros(void);
void watchdogEnable(uint32_t timeout);
void watchdogReset(void);
void watchdogSetup(void);
}

class Stream {
 public:
  virtual int available() = 0;
  virtual int read() = 0;
  size_t readBytes(char* buffer, size_t length);
  virtual size_t write(const uint8_t* buffer, size_t size) = 0;
  virtual ~Stream() = default;
};

// SerialUSB (USB/CDC.cpp).
class Serial_ : public Stream {
 public:
  void begin(uint32_t baud_count);
  int available(void) override;
  int availableForWrite(void);
  int read(void) override;
  size_t write(const uint8_t* buffer, size_t size) override;
  bool dtr();
};
extern Serial_ SerialUSB;

// Serial, the programming port (UARTClass.cpp).
class UARTClass : public Stream {
 public:
  void begin(const uint32_t baud);
  int available(void) override;
  int availableForWrite(void);
  int read(void) override;
  size_t write(const uint8_t* buffer, size_t size) override;
};
extern UARTClass Serial;

// The USB device controller's endpoint status registers (component_uotghs.h).
#define __I volatile const
struct Uotghs {
  uint32_t reserved[76];
  __I uint32_t UOTGHS_DEVEPTISR[10];
};
#define UOTGHS ((Uotghs*)0x400AC000U)
#define UOTGHS_DEVEPTISR_TXINI (0x1u << 0)
#define CDC_ENDPOINT_IN 3
#define CDC_TX CDC_ENDPOINT_IN  // USB/USBDesc.h
