// GENERATED copy of device/firmware/core/reference_model.cpp (python -m device.codegen): edit that.
#include "reference_model.h"

#include <math.h>  // sqrt and fabs only: correctly rounded everywhere

#include "detmath.h"
#include "protocol_generated.h"

namespace ocs {

namespace m = proto::model;

double isa_density(double h) {
  if (h >= m::kDensityFitLowM && h < m::kDensityFitHighM) {  // the troposphere: polynomial
    const double u = h * m::kDensityFitScale + m::kDensityFitOffset;
    double p = m::kDensityPoly[7];
    for (int i = 6; i >= 0; --i) p = p * u + m::kDensityPoly[i];
    return m::kIsaRho0 * p;
  }
  if (h < m::kIsaHTropopause) {
    const double theta = 1.0 + (m::kIsaLapseTroposphere / m::kIsaT0) * h;
    return m::kIsaRho0 * detmath::pow(theta, m::kIsaExpTroposphere - 1.0);
  }
  if (h < m::kIsaHStratosphere) {
    const double p = m::kIsaPTropopause * detmath::exp(-m::kIsaScaleIsothermal * (h - m::kIsaHTropopause));
    return p / (m::kRAir * m::kIsaTTropopause);
  }
  const double t = m::kIsaTTropopause + m::kIsaLapseStratosphere * (h - m::kIsaHStratosphere);
  const double p = m::kIsaPStratosphere * detmath::pow(t / m::kIsaTTropopause, m::kIsaExpStratosphere);
  return p / (m::kRAir * t);
}

void ReferenceModel::start(const RmParams& p) {
  p_ = p;
  drag_factor_ = 0.5 * (m::kPi * p.caliber_m * p.caliber_m / 4.0) * p.drag_coefficient;
  mass_flow_ = p.fuel_mass_kg / p.burn_time_s;
  inv_dry_mass_ = 1.0 / (p.mass_kg - p.fuel_mass_kg);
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

void ReferenceModel::rates(double t, const double* s, bool burning, double* out) const {
  const double v = s[kV], c = s[kCos], sn = s[kSin];
  const double inv_mass = burning ? 1.0 / (p_.mass_kg - mass_flow_ * t) : inv_dry_mass_;
  const double thrust = burning ? p_.thrust_n : 0.0;
  double gamma_rate;
  if (p_.relative) {
    // Thrust and drag both along the air-relative velocity (ax, ay), whose
    // direction in the path frame is (ce, se); drag from its squared length.
    const double ax = v * c + p_.wind_mps, ay = v * sn;
    const double squared = ax * ax + ay * ay;
    const double inv_speed = 1.0 / sqrt(squared + 1e-300);  // (as sim: no 0/0 in a calm)
    const double net = (thrust - drag_factor_ * isa_density(s[kY]) * squared) * inv_mass;
    out[kV] = net * ((ax * c + ay * sn) * inv_speed) - m::kG0 * sn;
    gamma_rate = (net * ((ay * c - ax * sn) * inv_speed) - m::kG0 * c) / v;
  } else {
    const double va = v + p_.wind_mps * c;  // air speed along the path
    const double drag = drag_factor_ * isa_density(s[kY]) * va * fabs(va);
    gamma_rate = -m::kG0 * c / v;
    out[kV] = (thrust - drag) * inv_mass - m::kG0 * sn;
  }
  out[kCos] = -sn * gamma_rate;
  out[kSin] = c * gamma_rate;
  out[kX] = v * c;
  out[kY] = v * sn;
}

void ReferenceModel::rk4(double t, double h, bool burning, double* s) const {
  double k1[kStates], k2[kStates], k3[kStates], k4[kStates], tmp[kStates];
  const double half = 0.5 * h, sixth = h / 6.0;
  rates(t, s, burning, k1);
  for (int i = 0; i < kStates; ++i) tmp[i] = s[i] + half * k1[i];
  rates(t + half, tmp, burning, k2);
  for (int i = 0; i < kStates; ++i) tmp[i] = s[i] + half * k2[i];
  rates(t + half, tmp, burning, k3);
  for (int i = 0; i < kStates; ++i) tmp[i] = s[i] + h * k3[i];
  rates(t + h, tmp, burning, k4);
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
  const double tb = p_.burn_time_s;
  if (t0 < tb && tb < t1) {  // land exactly on burnout
    rk4(t0, tb - t0, true, s);
    rk4(tb, t1 - tb, false, s);
  } else {
    rk4(t0, t1 - t0, t1 <= tb, s);
  }
  for (int i = 0; i < kStates; ++i) {
    if (!finite(s[i])) return outcome_ = Outcome::kNotFinite;
  }
  if (s[kY] < 0.0) {
    // Locate the impact on the Hermite cubic of y over this period, by bisection.
    double f0[kStates], f1[kStates];
    rates(t0, s_, t0 < tb, f0);
    rates(t1, s, t1 < tb, f1);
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
  ++n_;
  return Outcome::kFlying;
}

}  // namespace ocs
