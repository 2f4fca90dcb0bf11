// Instruction count of one RM step on the Cortex-M3, run under `qemu-system-arm
// -icount shift=0`, where virtual time advances 1 ns per instruction: the SysTick
// clock then counts instructions. Prints one line over UART0 and exits QEMU.
//
// It flies the parameter table's defaults (generated from the host's vehicle), a
// full flight under each wind model, and reports the mean over its steps.
#include "../core/device.h"
#include "board.h"

namespace {

void print(const char* s) {
  size_t n = 0;
  while (s[n]) ++n;
  size_t written = 0;
  board::uart_write(reinterpret_cast<const uint8_t*>(s), n, UINT64_MAX, written);  // stdio: waits
}

void print_u64(uint64_t v) {
  char digits[21];
  int i = 20;
  digits[i] = 0;
  do {
    digits[--i] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v);
  print(digits + i);
}

// One full flight of `p`; prints "<label>rm_steps=N <label>rm_step_instructions=M".
void measure(const ocs::RmParams& p, const char* label) {
  static ocs::ReferenceModel rm;
  rm.start(p);
  const uint64_t t0 = board::now_us();
  uint64_t steps = 0;
  while (rm.advance() == ocs::ReferenceModel::Outcome::kFlying) ++steps;
  const uint64_t ns = (board::now_us() - t0) * 1000u;  // 1 ns = 1 instruction
  print(label);
  print("rm_steps=");
  print_u64(steps);
  print(" ");
  print(label);
  print("rm_step_instructions=");
  print_u64(ns / (steps ? steps : 1));
}

}  // namespace

int main() {
  using namespace ocs::proto;
  board::init();
  ocs::RmParams p;
  p.pitch_rad = kParams[kPitchRad].default_value;
  p.wind_mps = kParams[kReferenceWindMps].default_value;
  p.mass_kg = kParams[kMassKg].default_value;
  p.fuel_mass_kg = kParams[kFuelMassKg].default_value;
  p.burn_time_s = kParams[kBurnTimeS].default_value;
  p.thrust_n = kParams[kThrustN].default_value;
  p.caliber_m = kParams[kCaliberM].default_value;
  p.launch_speed_mps = kParams[kLaunchSpeedMps].default_value;
  p.drag_coefficient = kParams[kDragCoefficient].default_value;
  p.sample_period_s = kParams[kSamplePeriodS].default_value;
  p.relative = false;
  measure(p, "");
  print(" ");
  p.relative = true;  // the same flight under the air-relative wind model
  measure(p, "relative_");
  print("\n");
  // Semihosting SYS_EXIT (ADP_Stopped_ApplicationExit): QEMU, started with
  // -semihosting-config enable=on, ends here instead of spinning.
  register uint32_t op asm("r0") = 0x18;
  register uint32_t arg asm("r1") = 0x20026;
  asm volatile("bkpt 0xAB" : : "r"(op), "r"(arg) : "memory");
  for (;;) {
  }
}
