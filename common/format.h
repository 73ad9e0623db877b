#pragma once
// Number formatting shared by every writer, and the one reader of a number a user typed.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>
#include <string>
#include <vector>

namespace xmr {

// Edit distance (insertions, deletions, substitutions and swaps of neighbours): how far a typed
// name is from a known one, for "did you mean" suggestions.
inline size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i)
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min(
          {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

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
