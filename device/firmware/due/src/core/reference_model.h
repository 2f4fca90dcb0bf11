// GENERATED copy of device/firmware/core/reference_model.h (python -m device.codegen): edit that.
// The reference model (RM) on the device: the point-mass flight of sim/, flown
// with the reference wind, fixed-step RK4 at the sample period, the step that
// contains burnout split exactly on it. No heap, no exceptions.
//
// The state carries cos(gamma) and sin(gamma) instead of gamma (d cos/dt =
// -sin * dgamma/dt, d sin/dt = cos * dgamma/dt): the same equations, without a
// sine or cosine per evaluation, which soft-float makes expensive. Either wind
// model of sim/_equations.py (the RM flies with alpha = 0): the study's, or the
// air-relative one, whose direction in the path frame needs a square root only.
#pragma once
#include <stdint.h>

namespace ocs {

struct RmParams {
  double pitch_rad = 0;
  double wind_mps = 0;  // reference wind, > 0 headwind
  double mass_kg = 0;
  double fuel_mass_kg = 0;
  double burn_time_s = 0;
  double thrust_n = 0;
  double caliber_m = 0;
  double launch_speed_mps = 0;
  double drag_coefficient = 0;
  double sample_period_s = 0;
  bool relative = false;  // the air-relative wind model (sim/_equations.py), else the study's
};

// ISA density at a geopotential altitude, the same three layers as sim/atmosphere.py.
double isa_density(double altitude_m);

class ReferenceModel {
 public:
  enum class Outcome : uint8_t { kFlying, kLanded, kNotFinite, kTooLong };

  void start(const RmParams& p);
  // Advances one sample period. kFlying: a new sample is ready. kLanded: the RM
  // reached the ground within this period; the state stays at the last sample
  // above ground and landing_*() hold the located impact. The RM's own guard:
  // kNotFinite when the state stops being finite, kTooLong past the maximum
  // flight time; the state stays at the last good sample. Once it is not flying,
  // it stays so until start().
  Outcome advance();

  uint32_t index() const { return n_; }
  double t() const { return t_; }
  double x() const { return s_[kX]; }
  double y() const { return s_[kY]; }
  double f_m() const;
  bool landed() const { return landed_; }
  double landing_time_s() const { return landing_t_; }
  double landing_range_m() const { return landing_x_; }

 private:
  enum { kV, kCos, kSin, kX, kY, kStates };
  void rates(double t, const double* s, bool burning, double* out) const;
  void rk4(double t, double h, bool burning, double* s) const;

  RmParams p_{};
  double drag_factor_ = 0, mass_flow_ = 0, inv_dry_mass_ = 0;  // 0.5 S Cx, dm/dt, 1/m
  double s_[kStates] = {0, 0, 0, 0, 0};
  double t_ = 0;
  uint32_t n_ = 0;
  Outcome outcome_ = Outcome::kFlying;
  bool landed_ = false;
  double landing_t_ = 0, landing_x_ = 0;
};

}  // namespace ocs
