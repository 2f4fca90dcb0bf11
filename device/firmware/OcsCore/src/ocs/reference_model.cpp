#include "reference_model.h"

#include <math.h>  // sqrt and fabs only: correctly rounded everywhere

#include "detmath.h"
#include "protocol_generated.h"

namespace ocs {

namespace m = proto::model;

void SiteAir::set(double site, double ground_temperature_c, double ground_pressure_hpa) {
  t_ground_ = ground_temperature_c + m::kKelvin;
  const double p_ground = 100.0 * ground_pressure_hpa;
  const double shift = t_ground_ - (m::kIsaT0 + m::kIsaLapseTroposphere * site);
  y_trop_ = m::kIsaHTropopause - site;  // the layers' tops above the launcher
  y_strat_ = m::kIsaHStratosphere - site;
  t_trop_ = m::kIsaTTropopause + shift;
  p_trop_ = p_ground * detmath::pow(t_trop_ / t_ground_, m::kIsaExpTroposphere);
  scale_iso_ = m::kG0 / (m::kRAir * t_trop_);
  p_strat_ = p_trop_ * detmath::exp(-scale_iso_ * (y_strat_ - y_trop_));
  rho_ground_ = p_ground / (m::kRAir * t_ground_);
  k_ = m::kIsaLapseTroposphere / t_ground_;
}

double SiteAir::temperature(double y) const {
  if (y < y_trop_) return t_ground_ + m::kIsaLapseTroposphere * y;
  if (y < y_strat_) return t_trop_;
  return t_trop_ + m::kIsaLapseStratosphere * (y - y_strat_);
}

double SiteAir::density(double y) const {
  if (y < y_trop_) {
    const double theta = 1.0 + k_ * y;
    if (theta >= m::kDensityFitLow && theta < m::kDensityFitHigh) {  // the polynomial
      const double u = theta * m::kDensityFitScale + m::kDensityFitOffset;
      double p = m::kDensityPoly[8];
      for (int i = 7; i >= 0; --i) p = p * u + m::kDensityPoly[i];
      return rho_ground_ * p;
    }
    return rho_ground_ * detmath::pow(theta, m::kIsaExpTroposphere - 1.0);
  }
  if (y < y_strat_) {
    return p_trop_ * detmath::exp(-scale_iso_ * (y - y_trop_)) / (m::kRAir * t_trop_);
  }
  const double t = temperature(y);
  return p_strat_ * detmath::pow(t / t_trop_, m::kIsaExpStratosphere) / (m::kRAir * t);
}

double SiteAir::sound_speed(double y) const { return sqrt(m::kGammaAir * m::kRAir * temperature(y)); }

double isa_pressure_hpa(double site) {
  const double t = m::kIsaT0 + m::kIsaLapseTroposphere * site;  // (a site is in the troposphere)
  return m::kIsaP0 * detmath::pow(t / m::kIsaT0, m::kIsaExpTroposphere) / 100.0;
}

RmParams RmParams::from_block(const double* v) {
  using namespace proto;
  RmParams p;
  p.pitch_rad = v[kPitchRad];
  p.mass_kg = v[kMassKg];
  p.fuel_mass_kg = v[kFuelMassKg];
  p.caliber_m = v[kCaliberM];
  p.launch_speed_mps = v[kLaunchSpeedMps];
  p.drag_form_factor = v[kDragFormFactor];
  p.sample_period_s = v[kSamplePeriodS];
  p.relative = v[kReferenceWindModel] != 0.0;  // 1: the air-relative model
  p.site_altitude_m = v[kSiteAltitudeM];
  p.ground_temperature_c = v[kGroundTemperatureC];
  p.ground_pressure_hpa = v[kGroundPressureHpa];
  p.thrust_points = static_cast<int>(v[kThrustPoints]);
  p.thrust_time_s = v + kThrustTimeS;
  p.thrust_n = v + kThrustN;
  p.drag_points = static_cast<int>(v[kDragPoints]);
  p.drag_mach = v + kDragMach;
  p.drag_cd = v + kDragCd;
  p.wind_points = static_cast<int>(v[kWindPoints]);
  p.wind_altitude_m = v + kWindAltitudeM;
  p.wind_mps = v + kWindMps;
  return p;
}

void ReferenceModel::start(const RmParams& p) {
  p_ = p;
  inv_dry_mass_ = 1.0 / (p.mass_kg - p.fuel_mass_kg);
  // The motor's pieces (as sim.motor.curve_motor): the mass from the impulse so far.
  segments_ = p.thrust_points - 1;
  double total = 0.0;
  for (int i = 0; i < segments_; ++i) {
    total += (p.thrust_time_s[i + 1] - p.thrust_time_s[i]) * (p.thrust_n[i] + p.thrust_n[i + 1]) / 2;
  }
  const double per_impulse = p.fuel_mass_kg / total;
  double impulse = 0.0;
  for (int i = 0; i < segments_; ++i) {
    const double dt = p.thrust_time_s[i + 1] - p.thrust_time_s[i];
    const double slope = (p.thrust_n[i + 1] - p.thrust_n[i]) / dt;
    knot_[i] = p.thrust_time_s[i];
    thrust0_[i] = p.thrust_n[i];
    thrust_slope_[i] = slope;
    mass0_[i] = p.mass_kg - per_impulse * impulse;
    flow0_[i] = per_impulse * p.thrust_n[i];
    flow_slope_[i] = per_impulse * slope;
    impulse += dt * (p.thrust_n[i] + p.thrust_n[i + 1]) / 2;
  }
  knot_[segments_] = p.thrust_time_s[segments_];  // the burnout
  // The drag table, 0.5 S k folded into each row.
  const double half_area = 0.5 * (m::kPi * p.caliber_m * p.caliber_m / 4.0) * p.drag_form_factor;
  drag_rows_ = p.drag_points;
  for (int i = 0; i < drag_rows_; ++i) {
    mach_[i] = p.drag_mach[i];
    drag_[i] = half_area * p.drag_cd[i];
  }
  for (int i = 0; i + 1 < drag_rows_; ++i) {
    drag_slope_[i] = (drag_[i + 1] - drag_[i]) / (mach_[i + 1] - mach_[i]);
  }
  wind_rows_ = p.wind_points;
  for (int i = 0; i < wind_rows_; ++i) {
    height_[i] = p.wind_altitude_m[i];
    wind_[i] = p.wind_mps[i];
  }
  for (int i = 0; i + 1 < wind_rows_; ++i) {
    wind_slope_[i] = (wind_[i + 1] - wind_[i]) / (height_[i + 1] - height_[i]);
  }
  air_.set(p.site_altitude_m, p.ground_temperature_c, p.ground_pressure_hpa);
  p_.thrust_time_s = p_.thrust_n = p_.drag_mach = p_.drag_cd = nullptr;  // (not kept)
  p_.wind_altitude_m = p_.wind_mps = nullptr;
  piece_ = 0;
  s_[kV] = p.launch_speed_mps;
  detmath::sincos(p.pitch_rad, s_[kSin], s_[kCos]);
  s_[kX] = s_[kY] = 0.0;
  t_ = 0.0;
  n_ = 0;
  outcome_ = Outcome::kFlying;
  landed_ = false;
  landing_t_ = landing_x_ = 0.0;
}

static bool finite(double v) { return v == v && v - v == 0.0; }  // not NaN, not infinite

double ReferenceModel::f_m() const { return sqrt(s_[kX] * s_[kX] + s_[kY] * s_[kY]); }

int ReferenceModel::piece_at(double t) const {
  for (int k = 0; k < segments_; ++k) {
    if (t < knot_[k + 1]) return k;
  }
  return segments_;
}

// A table as sim.motor.Table reads it: linear between its n rows (x strictly
// increasing, `slope` to the next row), held beyond the ends.
static double lookup(const double* x, const double* y, const double* slope, int n, double v) {
  if (n == 1 || v <= x[0]) return y[0];
  if (v >= x[n - 1]) return y[n - 1];
  int lo = 0, hi = n - 1;  // x[lo] < v < x[hi]: bisect to a row
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    if (x[mid] <= v) lo = mid; else hi = mid;
  }
  return y[lo] + (v - x[lo]) * slope[lo];
}

double ReferenceModel::drag_factor(double air_speed, double h) const {
  if (drag_rows_ == 1) return drag_[0];  // a constant Cx: no Mach number needed
  return lookup(mach_, drag_, drag_slope_, drag_rows_, air_speed / air_.sound_speed(h));
}

double ReferenceModel::wind_at(double y) const {  // (one row: a constant wind)
  return lookup(height_, wind_, wind_slope_, wind_rows_, y);
}

void ReferenceModel::rates(double t, const double* s, int piece, double* out) const {
  const double v = s[kV], c = s[kCos], sn = s[kSin];
  double inv_mass = inv_dry_mass_, thrust = 0.0;
  if (piece < segments_) {
    const double tau = t - knot_[piece];
    thrust = thrust0_[piece] + thrust_slope_[piece] * tau;
    inv_mass = 1.0 / (mass0_[piece] - tau * (flow0_[piece] + 0.5 * flow_slope_[piece] * tau));
  }
  double gamma_rate;
  if (p_.relative) {
    // Thrust and drag both along the air-relative velocity (ax, ay), whose
    // direction in the path frame is (ce, se); drag from its squared length.
    const double ax = v * c + wind_at(s[kY]), ay = v * sn;
    const double squared = ax * ax + ay * ay;
    const double speed = sqrt(squared + 1e-300);  // (as sim: no 0/0 in a calm)
    const double inv_speed = 1.0 / speed;
    const double drag = drag_factor(speed, s[kY]) * air_.density(s[kY]) * squared;
    const double net = (thrust - drag) * inv_mass;
    out[kV] = net * ((ax * c + ay * sn) * inv_speed) - m::kG0 * sn;
    gamma_rate = (net * ((ay * c - ax * sn) * inv_speed) - m::kG0 * c) / v;
  } else {
    const double va = v + wind_at(s[kY]) * c;  // air speed along the path
    const double drag = drag_factor(fabs(va), s[kY]) * air_.density(s[kY]) * va * fabs(va);
    gamma_rate = -m::kG0 * c / v;
    out[kV] = (thrust - drag) * inv_mass - m::kG0 * sn;
  }
  out[kCos] = -sn * gamma_rate;
  out[kSin] = c * gamma_rate;
  out[kX] = v * c;
  out[kY] = v * sn;
}

void ReferenceModel::rk4(double t, double h, int piece, double* s) const {
  double k1[kStates], k2[kStates], k3[kStates], k4[kStates], tmp[kStates];
  const double half = 0.5 * h, sixth = h / 6.0;
  rates(t, s, piece, k1);
  for (int i = 0; i < kStates; ++i) tmp[i] = s[i] + half * k1[i];
  rates(t + half, tmp, piece, k2);
  for (int i = 0; i < kStates; ++i) tmp[i] = s[i] + half * k2[i];
  rates(t + half, tmp, piece, k3);
  for (int i = 0; i < kStates; ++i) tmp[i] = s[i] + h * k3[i];
  rates(t + h, tmp, piece, k4);
  for (int i = 0; i < kStates; ++i) {
    const double middle = k2[i] + k3[i];
    s[i] += sixth * ((k1[i] + k4[i]) + (middle + middle));
  }
}

static double hermite(double h, double y0, double f0, double y1, double f1, double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * f0 + (-2 * s3 + 3 * s2) * y1 +
         (s3 - s2) * h * f1;
}

ReferenceModel::Outcome ReferenceModel::advance() {
  if (outcome_ != Outcome::kFlying) return outcome_;
  const double t0 = t_;
  const double t1 = static_cast<double>(n_ + 1) * p_.sample_period_s;  // no drift
  double s[kStates];
  for (int i = 0; i < kStates; ++i) s[i] = s_[i];
  int k = piece_;
  while (k < segments_ && t0 >= knot_[k + 1]) ++k;
  if (k == segments_ || t1 <= knot_[k + 1]) {  // no knot inside the period
    rk4(t0, t1 - t0, k, s);
  } else {  // land exactly on every knot inside it (the curve's points, the burnout)
    double t = t0;
    while (k < segments_ && knot_[k + 1] < t1) {
      rk4(t, knot_[k + 1] - t, k, s);
      t = knot_[k + 1];
      ++k;
    }
    rk4(t, t1 - t, k, s);
  }
  for (int i = 0; i < kStates; ++i) {
    if (!finite(s[i])) return outcome_ = Outcome::kNotFinite;
  }
  if (s[kY] < 0.0) {
    // Locate the impact on the Hermite cubic of y over this period, by bisection.
    double f0[kStates], f1[kStates];
    rates(t0, s_, piece_at(t0), f0);
    rates(t1, s, piece_at(t1), f1);
    const double h = t1 - t0;
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      if (hermite(h, s_[kY], f0[kY], s[kY], f1[kY], mid) >= 0.0) lo = mid; else hi = mid;
    }
    const double u = 0.5 * (lo + hi);
    landing_t_ = t0 + u * h;
    landing_x_ = hermite(h, s_[kX], f0[kX], s[kX], f1[kX], u);
    if (!finite(landing_t_) || !finite(landing_x_)) return outcome_ = Outcome::kNotFinite;
    if (landing_t_ > m::kMaxFlightTimeS) return outcome_ = Outcome::kTooLong;  // as sim.flight
    landed_ = true;
    return outcome_ = Outcome::kLanded;
  }
  if (t1 > m::kMaxFlightTimeS) return outcome_ = Outcome::kTooLong;
  for (int i = 0; i < kStates; ++i) s_[i] = s[i];
  t_ = t1;
  piece_ = k;
  ++n_;
  return Outcome::kFlying;
}

}  // namespace ocs
