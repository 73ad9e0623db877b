#pragma once
// Number formatting shared by every writer, and the one reader of a number a user typed.

#include <charconv>
#include <cmath>
#include <exception>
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

// The whole of `text` as a finite number (std::stod's syntax: "1e-3", " 2" with leading space);
// false for an empty text, trailing characters, an overflow, inf or nan.
inline bool ParseFinite(const std::string& text, double* value) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

}  // namespace xmr
