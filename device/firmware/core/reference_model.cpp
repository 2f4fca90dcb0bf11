#include "reference_model.h"

#include <math.h>  // sqrt and fabs only: correctly rounded everywhere

#include "detmath.h"
#include "protocol_generated.h"

namespace ocs {

namespace m = proto::model;

double isa_density(double h) {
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
  area_ = m::kPi * p.caliber_m * p.caliber_m / 4.0;
  mass_flow_ = p.fuel_mass_kg / p.burn_time_s;
  s_[0] = p.launch_speed_mps;
  s_[1] = p.pitch_rad;
  s_[2] = s_[3] = 0.0;
  t_ = 0.0;
  n_ = 0;
  landed_ = false;
  landing_t_ = landing_x_ = 0.0;
}

double ReferenceModel::f_m() const { return sqrt(s_[2] * s_[2] + s_[3] * s_[3]); }

void ReferenceModel::rates(double t, const double* s, bool burning, double* out) const {
  double sg, cg;
  detmath::sincos(s[1], sg, cg);
  const double v = s[0];
  const double mass = burning ? p_.mass_kg - mass_flow_ * t : p_.mass_kg - p_.fuel_mass_kg;
  const double thrust = burning ? p_.thrust_n : 0.0;
  const double va = v + p_.wind_mps * cg;  // air speed along the path
  const double drag = 0.5 * isa_density(s[3]) * va * fabs(va) * area_ * p_.drag_coefficient;
  out[0] = (thrust - drag) / mass - m::kG0 * sg;
  out[1] = -m::kG0 * cg / v;
  out[2] = v * cg;
  out[3] = v * sg;
}

void ReferenceModel::rk4(double t, double h, bool burning, double* s) const {
  double k1[4], k2[4], k3[4], k4[4], tmp[4];
  rates(t, s, burning, k1);
  for (int i = 0; i < 4; ++i) tmp[i] = s[i] + 0.5 * h * k1[i];
  rates(t + 0.5 * h, tmp, burning, k2);
  for (int i = 0; i < 4; ++i) tmp[i] = s[i] + 0.5 * h * k2[i];
  rates(t + 0.5 * h, tmp, burning, k3);
  for (int i = 0; i < 4; ++i) tmp[i] = s[i] + h * k3[i];
  rates(t + h, tmp, burning, k4);
  for (int i = 0; i < 4; ++i) s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static double hermite(double h, double y0, double f0, double y1, double f1, double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * f0 + (-2 * s3 + 3 * s2) * y1 +
         (s3 - s2) * h * f1;
}

bool ReferenceModel::advance() {
  if (landed_) return false;
  const double t0 = t_;
  const double t1 = static_cast<double>(n_ + 1) * p_.sample_period_s;  // no drift
  double s[4] = {s_[0], s_[1], s_[2], s_[3]};
  const double tb = p_.burn_time_s;
  if (t0 < tb && tb < t1) {  // land exactly on burnout
    rk4(t0, tb - t0, true, s);
    rk4(tb, t1 - tb, false, s);
  } else {
    rk4(t0, t1 - t0, t1 <= tb, s);
  }
  if (s[3] < 0.0) {
    // Locate the impact on the Hermite cubic of y over this period, by bisection.
    double f0[4], f1[4];
    rates(t0, s_, t0 < tb, f0);
    rates(t1, s, t1 < tb, f1);
    const double h = t1 - t0;
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      if (hermite(h, s_[3], f0[3], s[3], f1[3], mid) >= 0.0) lo = mid; else hi = mid;
    }
    const double u = 0.5 * (lo + hi);
    landing_t_ = t0 + u * h;
    landing_x_ = hermite(h, s_[2], f0[2], s[2], f1[2], u);
    landed_ = true;
    return false;
  }
  for (int i = 0; i < 4; ++i) s_[i] = s[i];
  t_ = t1;
  ++n_;
  return true;
}

}  // namespace ocs
