// Consistent Overhead Byte Stuffing: frames contain no 0x00, which delimits them.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace ocs {
namespace cobs {

// Worst-case encoded size of n bytes (without the delimiter).
constexpr size_t max_encoded(size_t n) { return n + n / 254 + 1; }

// Encodes n bytes into out (capacity >= max_encoded(n)); returns the encoded length.
size_t encode(const uint8_t* in, size_t n, uint8_t* out);

// Decodes an encoded frame (no delimiter) into out; returns the decoded length,
// or 0 when the input is not valid COBS or would not fit in `capacity`.
size_t decode(const uint8_t* in, size_t n, uint8_t* out, size_t capacity);

}  // namespace cobs
}  // namespace ocs
