// Little-endian fields of the wire packets: a value loaded from or stored at a byte pointer, unaligned.
// The hosts telesar runs on (x86-64, aarch64) are little-endian, so the bytes are the value's own.
#pragma once

#include <cstdint>
#include <cstring>

namespace telesar::detail {

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

template <typename T>
void store(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

}  // namespace telesar::detail
