// The reference model (RM) on the device: the point-mass flight of sim/, flown
// with the reference wind, fixed-step RK4 at the sample period, a step that
// contains a knot of the thrust curve (a point, the burnout) split exactly on it.
// No heap, no exceptions.
//
// The motor is a thrust curve (sim/motor.py): linear between its points, the mass
// from the impulse so far (quadratic within a segment), so a constant motor is
// two points. The drag coefficient is a Mach table, linear between its rows and
// held beyond the ends (one row: a constant Cx), times the form factor. The RM's
// wind is a table of height too (one row: a constant wind), and the air the site's
// (sim.atmosphere.Air): the standard's layers shifted by the ground temperature,
// the pressure from the ground pressure, all of it precomputed at start().
//
// The state carries cos(gamma) and sin(gamma) instead of gamma (d cos/dt =
// -sin * dgamma/dt, d sin/dt = cos * dgamma/dt): the same equations, without a
// sine or cosine per evaluation, which soft-float makes expensive. Either wind
// model of sim/_equations.py (the RM flies with alpha = 0): the study's, or the
// air-relative one, whose direction in the path frame needs a square root only.
#pragma once
#include <stdint.h>

#include "protocol_generated.h"

namespace ocs {

struct RmParams {
  double pitch_rad = 0;
  double mass_kg = 0;
  double fuel_mass_kg = 0;
  double caliber_m = 0;
  double launch_speed_mps = 0;
  double drag_form_factor = 1;
  double sample_period_s = 0;
  bool relative = false;  // the air-relative wind model (sim/_equations.py), else the study's
  double site_altitude_m = 0;  // the site's air: the launcher's altitude, the ground's
  double ground_temperature_c = 0;  // temperature and pressure
  double ground_pressure_hpa = 0;
  // The curves (read at start(), not kept): points, then each column.
  int thrust_points = 0;  // 2..kCurvePoints, times from 0 strictly increasing
  const double* thrust_time_s = nullptr;
  const double* thrust_n = nullptr;
  int drag_points = 0;  // 1..kCurvePoints, Mach strictly increasing
  const double* drag_mach = nullptr;
  const double* drag_cd = nullptr;
  int wind_points = 0;  // 1..kCurvePoints, heights strictly increasing
  const double* wind_altitude_m = nullptr;
  const double* wind_mps = nullptr;  // > 0 headwind

  // The RM's inputs from a parameter block (the values in the table's index order);
  // the curves point into it.
  static RmParams from_block(const double* values);
};

// A site's air (sim.atmosphere.Air) at a height y above the launcher: the same three
// layers, shifted. Built once from the site's three values.
class SiteAir {
 public:
  void set(double site_altitude_m, double ground_temperature_c, double ground_pressure_hpa);
  double density(double y) const;
  double sound_speed(double y) const;  // sqrt(gamma R T): the Mach number's denominator

 private:
  double temperature(double y) const;
  double t_ground_ = 0, rho_ground_ = 0, k_ = 0;  // theta = 1 + k y below the tropopause
  double y_trop_ = 0, y_strat_ = 0, t_trop_ = 0, p_trop_ = 0, scale_iso_ = 0, p_strat_ = 0;
};

// The standard atmosphere's pressure at a site, hPa (as sim.atmosphere.isa_pressure_hpa):
// what a site's ground pressure is checked against.
double isa_pressure_hpa(double site_altitude_m);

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
  static constexpr int kMaxPoints = proto::kCurvePoints;
  // piece: a segment of the thrust curve (0..segments_-1), or segments_ for the coast.
  void rates(double t, const double* s, int piece, double* out) const;
  void rk4(double t, double h, int piece, double* s) const;
  int piece_at(double t) const;
  double drag_factor(double air_speed, double altitude_m) const;  // 0.5 S k Cd(Mach)
  double wind_at(double altitude_m) const;

  RmParams p_{};
  double inv_dry_mass_ = 0;
  // The motor's pieces: each segment's start, its thrust and the thrust's slope,
  // the mass at its start, the mass flow and its slope; knot_[segments_] = burnout.
  int segments_ = 0;
  double knot_[kMaxPoints] = {};
  double thrust0_[kMaxPoints] = {}, thrust_slope_[kMaxPoints] = {};
  double mass0_[kMaxPoints] = {}, flow0_[kMaxPoints] = {}, flow_slope_[kMaxPoints] = {};
  // The drag: each row's Mach, 0.5 S k Cd and the slope to the next row.
  int drag_rows_ = 0;
  double mach_[kMaxPoints] = {}, drag_[kMaxPoints] = {}, drag_slope_[kMaxPoints] = {};
  // The wind: each row's height, wind and the slope to the next row.
  int wind_rows_ = 0;
  double height_[kMaxPoints] = {}, wind_[kMaxPoints] = {}, wind_slope_[kMaxPoints] = {};
  SiteAir air_;
  int piece_ = 0;  // the piece the last sample is in
  double s_[kStates] = {0, 0, 0, 0, 0};
  double t_ = 0;
  uint32_t n_ = 0;
  Outcome outcome_ = Outcome::kFlying;
  bool landed_ = false;
  double landing_t_ = 0, landing_x_ = 0;
};

}  // namespace ocs
