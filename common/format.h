#pragma once
// Number formatting shared by every writer.

#include <charconv>
#include <cmath>
#include <string>

namespace xmr {

// Formats a double so that it reads back bit-identically (shortest round trip).
inline std::string FormatDouble(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// A count or limit in messages: rounded, in plain digits ("10000000", not "1e+07").
inline std::string WholeNumber(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, std::nearbyint(v), std::chars_format::fixed, 0);
  return std::string(buf, r.ptr);
}

}  // namespace xmr
