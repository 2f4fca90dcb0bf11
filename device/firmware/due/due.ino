// Arduino Due (SAM3X8E, Cortex-M3, 84 MHz): the portable core on USB serial.
// Thin glue only: bytes in, bytes out, a microsecond clock, a watchdog, the flash
// that keeps the committed set, the TRNG for the session nonces. The core is the
// Arduino library OcsCore (../OcsCore), which the Arduino build compiles with the
// sketch once it is installed or named (`--library`; docs/reference/unit.md). Sessions
// need nothing here: the host's SESSION message (with its leading delimiter) stops a
// departed host's stream and clears its half frame.
//
// Built against the real Arduino SAM core by `make due` (../Makefile); flashed with
// `ocsbench device flash --board due`. The QEMU mps2-an385 build (../qemu) runs the same core on the
// same CPU core, with the same bounded write (ocs/link.h).
#include <OcsCore.h>

// 1: SerialUSB, the native USB port (no baud rate, full speed). 0: Serial, the
// programming port through the 16U2 bridge at 115200 baud (opening it resets the
// board, see the README), whose writes go to the core's ring buffer.
#define OCS_NATIVE_USB 1
#if OCS_NATIVE_USB
#define OCS_PORT SerialUSB
#else
#define OCS_PORT Serial
#endif

namespace {

constexpr uint32_t kWatchdogMs = 2000;  // loop() runs every few ms; a hang resets the board

// micros() wraps every 71.6 minutes; the core wants a monotonic 64-bit clock.
// The difference of two readings is right across a wrap (unsigned arithmetic).
uint64_t now_us() {
  static uint32_t last = 0;
  static uint64_t total = 0;
  const uint32_t now = micros();
  total += static_cast<uint32_t>(now - last);
  last = now;
  return total;
}

// SerialUSB.write() spins in UDD_Send until the IN endpoint has a free bank
// (TXINI): a host that keeps DTR up and stops reading would hang the board there
// for ever. So a write goes out only when a bank is free; the sink waits for one,
// bounded (kWriteTimeoutS a frame). A frame is at most 2 x 56 bytes, one bank of
// the 512-byte endpoint, so UDD_Send then finds the bank free at once.
class PortChannel : public ocs::Channel {
 public:
  long read_some(uint8_t* buf, size_t n) override {
    const int waiting = OCS_PORT.available();
    if (waiting <= 0) return 0;
    const size_t k = n < static_cast<size_t>(waiting) ? n : static_cast<size_t>(waiting);
    return static_cast<long>(OCS_PORT.readBytes(reinterpret_cast<char*>(buf), k));
  }
  long write_some(const uint8_t* data, size_t n) override {
    if (!listening()) return static_cast<long>(n);  // no host has the port open: lost, as on a UART
    if (!room(n)) return 0;
    return static_cast<long>(OCS_PORT.write(data, n));
  }
  void wait_writable(uint32_t max_us) override {
    const uint32_t start = micros();
    while (listening() && !room(1) && micros() - start < max_us) watchdogReset();
  }

 private:
  static bool listening() {
#if OCS_NATIVE_USB
    return OCS_PORT.dtr();
#else
    return true;  // a UART has no DTR here: its bytes always go out
#endif
  }
  static bool room(size_t n) {
#if OCS_NATIVE_USB
    (void)n;
    return UOTGHS->UOTGHS_DEVEPTISR[CDC_TX] & UOTGHS_DEVEPTISR_TXINI;
#else
    return OCS_PORT.availableForWrite() >= static_cast<int>(n);  // the UART drains by itself
#endif
  }
};

// The committed set in the SAM3X's own flash: ocs/page_ring.h's ring over the top
// kRingPages pages of bank 1 (EFC1), far from the sketch in bank 0, so the CPU goes
// on running from bank 0 while bank 1 programs (no RAM function needed). A record
// (the committed set with its curve and wind tables, 3,037 bytes) takes 12 pages;
// flash endures 10,000 erase/write cycles a page: 120 pages (30 KB of bank 1's
// 256 KB), 10 records, 100,000 writes (a COMMIT, or a boot). Uploading a sketch
// erases it.
extern "C" uint32_t _etext, _srelocate, _erelocate;  // the SAM core's flash.ld

class Bank1Flash : public ocs::PageFlash {
 public:
  static constexpr uint32_t kRingPages = 120;

  const uint8_t* page(uint32_t index) const override {
    // (Where the sketch reaches the ring its pages are code, never a record: they are
    // read as erased, so nothing there is loaded.)
    static const uint8_t kErased[kPageBytes] = {};
    return clear_of_the_sketch() ? reinterpret_cast<const uint8_t*>(address(index)) : kErased;
  }
  bool program(uint32_t index, const uint32_t (&words)[kPageBytes / 4]) override {
    if (!clear_of_the_sketch()) return false;  // a sketch this large reaches the ring
    // SAM3X errata: a page may be written wrong unless the flash runs 6 wait states
    // while it is programmed (the core runs 4 at 84 MHz): 6 for the write, then back.
    const uint32_t fmr0 = EFC0->EEFC_FMR, fmr1 = EFC1->EEFC_FMR;
    EFC0->EEFC_FMR = (fmr0 & ~EEFC_FMR_FWS_Msk) | EEFC_FMR_FWS(6);
    EFC1->EEFC_FMR = (fmr1 & ~EEFC_FMR_FWS_Msk) | EEFC_FMR_FWS(6);
    // The page's latch buffer takes 32-bit writes at the page's address; then one
    // erase-and-write-page command through the ROM's IAP routine.
    volatile uint32_t* latch = reinterpret_cast<volatile uint32_t*>(address(index));
    for (uint32_t i = 0; i < kPageBytes / 4; ++i) latch[i] = words[i];
    const uint32_t command =
        EEFC_FCR_FKEY(0x5A) | EEFC_FCR_FARG(kFirstPage + index) | EEFC_FCR_FCMD(0x03);  // EWP
    IapFunction iap = *reinterpret_cast<IapFunction*>(kIapEntry);
    const uint32_t status = iap(1, command);  // EFC1
    EFC0->EEFC_FMR = fmr0;
    EFC1->EEFC_FMR = fmr1;
    return (status & (EEFC_FSR_FCMDE | EEFC_FSR_FLOCKE)) == 0;
  }

  // The sketch's image in flash (code, then the initial data) ends below the ring.
  static bool clear_of_the_sketch() {
    const uint32_t end = reinterpret_cast<uint32_t>(&_etext) +
                         (reinterpret_cast<uint32_t>(&_erelocate) -
                          reinterpret_cast<uint32_t>(&_srelocate));
    return end <= address(0);
  }

 private:
  using IapFunction = uint32_t (*)(uint32_t efc_index, uint32_t command);
  static constexpr uint32_t kIapEntry = 0x00100008u;  // the ROM's IAP entry (datasheet 20.4.3)
  static constexpr uint32_t kBank1 = 0x000C0000u;     // IFLASH1_ADDR, 1,024 pages
  static constexpr uint32_t kFirstPage = 1024 - kRingPages;
  static uint32_t address(uint32_t index) { return kBank1 + (kFirstPage + index) * kPageBytes; }
};

// The SAM3X's true random number generator, for the session nonces.
void entropy(uint8_t* out, size_t n) {
  for (size_t i = 0; i < n; i += 4) {
    const uint32_t start = micros();
    while (!(trng_get_interrupt_status(TRNG) & TRNG_ISR_DATRDY) && micros() - start < 1000) {
    }
    const uint32_t word = trng_read_output_data(TRNG);
    for (size_t j = 0; j < 4 && i + j < n; ++j) out[i + j] = static_cast<uint8_t>(word >> (8 * j));
  }
}

// f_m on the DAC0 pin (12 bits, about 1/6 to 5/6 of 3.3 V), for an I/O board as
// the study's; the scale is pushed (analog_offset_m, analog_span_m).
class Dac0 : public ocs::AnalogOut {
 public:
  void put(uint16_t code) override { analogWrite(DAC0, code); }
};

PortChannel port;
Dac0 dac0;
Bank1Flash bank1;
ocs::PageRing flash(bank1, Bank1Flash::kRingPages);
ocs::ChannelSink sink(now_us, static_cast<uint64_t>(ocs::proto::model::kWriteTimeoutS * 1e6));
ocs::Device device("0.2.0", "arduino-due", sink);

}  // namespace

// The SAM core calls watchdogSetup() before setup(); its default disables the
// watchdog (WDT_MR can be written once after reset), so enabling it happens here.
void watchdogSetup() { watchdogEnable(kWatchdogMs); }

void setup() {
  OCS_PORT.begin(115200);
  sink.attach(&port);
  pmc_enable_periph_clk(ID_TRNG);
  trng_enable(TRNG);
  device.set_entropy(entropy);
  device.set_link(ocs::LinkKind::kUsb);  // no WiFi: nothing to pair (PAIR: no_storage)
  device.boot_from(flash);  // the committed set from the flash ring, checked whole
  analogWriteResolution(12);
  device.set_analog(&dac0);
}

void loop() {
  watchdogReset();
  uint8_t buf[64];  // at most this much per pass, then poll(): a flood cannot starve it
  const long n = port.read_some(buf, sizeof buf);
  if (n > 0) device.feed(buf, static_cast<size_t>(n), now_us());
  device.poll(now_us());
}
