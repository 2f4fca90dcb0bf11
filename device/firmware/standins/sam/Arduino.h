// Stand-in for ArduinoCore-sam's Arduino.h: only what due/due.ino uses, with the
// core's signatures (cores/arduino: wiring.h, wiring_analog.h, variant.h, watchdog.h, Stream.h, UARTClass.h,
// USB/USBAPI.h, USB/USBDesc.h; system/libsam: pmc.h, trng.h; system/CMSIS:
// component_uotghs.h, component_efc.h, component_trng.h, sam3x8e.h). Declarations only.
#pragma once
#include <stddef.h>
#include <stdint.h>

static const uint8_t DAC0 = 66;  // variant.h
extern "C" {
void analogWriteResolution(int res);
void analogWrite(uint32_t ulPin, uint32_t ulValue);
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

// The flash controllers (component_efc.h, sam3x8e.h).
struct Efc {
  volatile uint32_t EEFC_FMR;
  volatile uint32_t EEFC_FCR;
  volatile const uint32_t EEFC_FSR;
  volatile const uint32_t EEFC_FRR;
};
#define EFC0 ((Efc*)0x400E0A00U)
#define EFC1 ((Efc*)0x400E0C00U)
#define EEFC_FMR_FWS_Msk (0xfu << 8)
#define EEFC_FMR_FWS(value) ((EEFC_FMR_FWS_Msk & ((value) << 8)))
// The flash controller's command and status bits (component_efc.h).
#define EEFC_FCR_FCMD(value) ((0xffu << 0) & ((value) << 0))
#define EEFC_FCR_FARG(value) ((0xffffu << 8) & ((value) << 8))
#define EEFC_FCR_FKEY(value) ((0xffu << 24) & ((value) << 24))
#define EEFC_FSR_FCMDE (0x1u << 1)
#define EEFC_FSR_FLOCKE (0x1u << 2)

// The true random number generator (component_trng.h, sam3x8e.h, libsam trng.h, pmc.h).
struct Trng;
#define TRNG ((Trng*)0x400BC000U)
#define TRNG_ISR_DATRDY (0x1u << 0)
#define ID_TRNG (41)
extern "C" {
uint32_t pmc_enable_periph_clk(uint32_t ul_id);
void trng_enable(Trng* p_trng);
uint32_t trng_get_interrupt_status(Trng* p_trng);
uint32_t trng_read_output_data(Trng* p_trng);
}
