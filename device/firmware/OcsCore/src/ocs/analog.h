// The analog output of f_m (the study's path to its real-time I/O board): a code
// of the board's 12-bit DAC, scaled by two pushed parameters. spec.dac_code is the
// same computation in Python, checked against every SAMPLE the unit sends.
#pragma once
#include <stdint.h>

#include "protocol_generated.h"

namespace ocs {

// The fraction of the span, scaled to the codes, rounded half up, clipped.
inline uint16_t dac_code(double f_m, double offset_m, double span_m) {
  const double top = static_cast<double>(proto::model::kDacTop);
  const double x = (f_m - offset_m) / span_m * top;
  if (!(x > 0.0)) return 0;  // (NaN too)
  if (x >= top) return static_cast<uint16_t>(proto::model::kDacTop);
  return static_cast<uint16_t>(x + 0.5);  // positive: the cast is floor
}

// Where a board puts the code (its DAC); boards without one have none.
class AnalogOut {
 public:
  virtual void put(uint16_t code) = 0;

 protected:
  ~AnalogOut() = default;
};

}  // namespace ocs
