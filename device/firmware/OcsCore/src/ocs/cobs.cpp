#include "cobs.h"

namespace ocs {
namespace cobs {

size_t encode(const uint8_t* in, size_t n, uint8_t* out) {
  size_t code_at = 0, w = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
    } else {
      out[w++] = in[i];
      if (++code == 0xFF) {
        out[code_at] = code;
        code_at = w++;
        code = 1;
      }
    }
  }
  out[code_at] = code;
  return w;
}

size_t decode(const uint8_t* in, size_t n, uint8_t* out, size_t capacity) {
  size_t r = 0, w = 0;
  while (r < n) {
    const uint8_t code = in[r++];
    if (code == 0) return 0;
    for (uint8_t i = 1; i < code; ++i) {
      if (r >= n || in[r] == 0 || w >= capacity) return 0;
      out[w++] = in[r++];
    }
    if (code != 0xFF && r < n) {
      if (w >= capacity) return 0;
      out[w++] = 0;
    }
  }
  return w;
}

}  // namespace cobs
}  // namespace ocs
