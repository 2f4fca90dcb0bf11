// Little-endian field access for message bodies (any host byte order).
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>

namespace ocs {
namespace wire {

inline void put_u8(uint8_t* p, uint8_t v) { p[0] = v; }
inline void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline void put_u64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline void put_f64(uint8_t* p, double v) {
  uint64_t bits;
  memcpy(&bits, &v, sizeof bits);  // IEEE-754 on every target here
  put_u64(p, bits);
}
template <class T, size_t N>
inline void put_bytes(uint8_t* p, const T (&s)[N]) {
  static_assert(sizeof(T) == 1, "bytes or text");
  memcpy(p, s, N);
}

inline void get_u8(const uint8_t* p, uint8_t& v) { v = p[0]; }
inline void get_u16(const uint8_t* p, uint16_t& v) {
  v = static_cast<uint16_t>(p[0] | (p[1] << 8));
}
inline void get_u32(const uint8_t* p, uint32_t& v) {
  v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(p[i]) << (8 * i);
}
inline void get_u64(const uint8_t* p, uint64_t& v) {
  v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(p[i]) << (8 * i);
}
inline void get_f64(const uint8_t* p, double& v) {
  uint64_t bits;
  get_u64(p, bits);
  memcpy(&v, &bits, sizeof v);
}
template <class T, size_t N>
inline void get_bytes(const uint8_t* p, T (&s)[N]) {
  static_assert(sizeof(T) == 1, "bytes or text");
  memcpy(s, p, N);
}

}  // namespace wire
}  // namespace ocs
