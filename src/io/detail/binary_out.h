#pragma once
// Appending little-endian binary values to a byte string (PLY writers).

#include <cstring>
#include <string>

namespace coverpath::detail {

template <typename T>
void append_binary(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // x86-64 and ARM64 are little-endian
  out.append(bytes, sizeof(T));
}

}  // namespace coverpath::detail
