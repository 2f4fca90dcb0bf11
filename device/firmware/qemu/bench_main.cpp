// Instruction count of one RM step on the Cortex-M3, run under `qemu-system-arm
// -icount shift=0`, where virtual time advances 1 ns per instruction: the SysTick
// clock then counts instructions. Prints one line over UART0 and exits QEMU.
//
// It flies the parameter table's defaults (generated from the host's vehicle), a
// full flight under each wind model, and reports the mean over its steps.
#include "ocs/device.h"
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
  static double defaults[kParamCount];
  for (int i = 0; i < kParamCount; ++i) defaults[i] = kParams[i].default_value;
  ocs::RmParams p = ocs::RmParams::from_block(defaults);
  p.relative = false;
  measure(p, "");
  print(" ");
  p.relative = true;  // the same flight under the air-relative wind model
  measure(p, "relative_");
  print(" ");
  // The example vehicle's curves (examples/m122-shaped.eng with its (0, 0), and
  // examples/cd-122mm.csv at its calibrated form factor): the cost of the knots and
  // of a Mach lookup (a square root and a bisection) every evaluation.
  static const double kTimes[] = {0.0, 0.02, 0.05, 0.20, 0.60, 1.00, 1.40, 1.60, 1.70, 1.75};
  static const double kThrust[] = {0, 18502, 27753, 26211, 24669, 24155, 23128, 16446, 4112, 0};
  static const double kMach[] = {0.0, 0.6, 0.8, 0.9, 1.0, 1.1, 1.2, 1.5, 2.0, 2.5, 3.0};
  static const double kCd[] = {0.30, 0.30, 0.32, 0.36, 0.46, 0.52, 0.51, 0.46, 0.40, 0.36, 0.33};
  p.relative = false;
  p.thrust_points = 10, p.thrust_time_s = kTimes, p.thrust_n = kThrust;
  p.drag_points = 11, p.drag_mach = kMach, p.drag_cd = kCd, p.drag_form_factor = 2.4242008;
  measure(p, "curves_");
  print(" ");
  // The study's vehicle at a hot high site with examples/wind-forecast.csv: the
  // cost of the wind table's lookup (a bisection every evaluation).
  static const double kHeights[] = {0, 300, 1000, 2000, 3000, 4500};
  static const double kWinds[] = {6, 8, 11, 13, 14, 12};
  p = ocs::RmParams::from_block(defaults);
  p.site_altitude_m = 2500.0, p.ground_temperature_c = 35.0, p.ground_pressure_hpa = 765.0;
  p.wind_points = 6, p.wind_altitude_m = kHeights, p.wind_mps = kWinds;
  measure(p, "weather_");
  print("\n");
  // Semihosting SYS_EXIT (ADP_Stopped_ApplicationExit): QEMU, started with
  // -semihosting-config enable=on, ends here instead of spinning.
  register uint32_t op asm("r0") = 0x18;
  register uint32_t arg asm("r1") = 0x20026;
  asm volatile("bkpt 0xAB" : : "r"(op), "r"(arg) : "memory");
  for (;;) {
  }
}
