#pragma once
// Number formatting shared by every writer.

#include <charconv>
#include <string>

namespace xmr {

// Formats a double so that it reads back bit-identically (shortest round trip).
inline std::string FormatDouble(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace xmr
