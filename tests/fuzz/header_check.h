#pragma once
// A small C front end for the headers export-c writes, fast enough to run on every fuzz input
// (a compiler per input would be 10^4 times slower): it reads the subset of C99 those headers
// use (comments, the include guard, #include, #define NAME LITERAL, and
// `static const TYPE name[N] = {LITERAL, ...};`) and checks what a compiler with
// -Wall -Werror -pedantic and the core would: every literal is a valid C literal that fits its
// type (int32_t: |v| <= 2^31 - 1 written as a literal; float: finite, |v| <= FLT_MAX); fixed-point
// lags lie inside the core's half period, Q31 weights inside int32_t, and Q15 weights (held in
// int32_t) within the sum |w| < 1.9 that keeps the core's accumulator in range; an array holds
// exactly its declared count; every comment closes and no text outside a comment is stray; and
// no identifier meets the core's (compensator/lagging_domain_core.h). Returns "" for a header
// that passes, else what is wrong.

#include <cctype>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "xmrsim/compensator/export_c.h"

namespace xmr::testing {

// A C integer literal (decimal, optional sign) and its value; false if it is not one or does
// not fit a long long.
inline bool IntLiteral(const std::string& t, long long* v) {
  size_t i = (t[0] == '-') ? 1 : 0;
  if (i >= t.size()) return false;
  for (size_t k = i; k < t.size(); ++k)
    if (!std::isdigit(static_cast<unsigned char>(t[k]))) return false;
  errno = 0;
  *v = std::strtoll(t.c_str(), nullptr, 10);
  return errno == 0;
}

// A C float literal with the f suffix (digits, optional fraction and exponent) and its value.
inline bool FloatLiteral(const std::string& t, double* v) {
  if (t.size() < 2 || t.back() != 'f') return false;
  const std::string body = t.substr(0, t.size() - 1);
  size_t i = body[0] == '-' ? 1 : 0, digits = 0;
  bool dot = false, exp = false;
  for (; i < body.size(); ++i) {
    const char c = body[i];
    if (std::isdigit(static_cast<unsigned char>(c))) {
      ++digits;
    } else if (c == '.' && !dot && !exp) {
      dot = true;
    } else if ((c == 'e' || c == 'E') && !exp && digits > 0) {
      exp = true;
      if (i + 1 < body.size() && (body[i + 1] == '+' || body[i + 1] == '-')) ++i;
      digits = 0;
    } else {
      return false;
    }
  }
  if (digits == 0 || (!dot && !exp)) return false;  // "1f" is not a float literal in C
  *v = std::strtod(body.c_str(), nullptr);
  return std::isfinite(*v) && std::abs(*v) <= FLT_MAX;
}

inline std::string CheckGeneratedHeader(const std::string& text) {
  // Comments out, each closed; a stray "*/" outside one is an error.
  std::string code;
  for (size_t i = 0; i < text.size();) {
    if (text.compare(i, 2, "/*") == 0) {
      const size_t end = text.find("*/", i + 2);
      if (end == std::string::npos) return "a comment that does not close";
      code += ' ';
      i = end + 2;
    } else if (text.compare(i, 2, "*/") == 0) {
      return "'*/' outside a comment";
    } else if (text.compare(i, 2, "//") == 0) {
      const size_t end = text.find('\n', i);
      i = end == std::string::npos ? text.size() : end;
    } else {
      code += text[i++];
    }
  }
  std::set<std::string> core;
  for (const char* id : compensator::kCoreIdentifiers) core.insert(id);
  const bool q16 = code.find("_w_q15[") != std::string::npos;
  const bool q32 = code.find("_w_q31[") != std::string::npos;
  std::istringstream lines(code);
  std::string guard;
  int opened = 0, closed = 0, arrays = 0;
  for (std::string line; std::getline(lines, line);) {
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    const size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos) continue;
    line = line.substr(first);
    std::istringstream w(line);
    std::string a, name, value;
    w >> a;
    if (a == "#ifndef") {
      w >> guard;
      ++opened;
      if (core.count(guard) != 0) return "the include guard " + guard + " is the core's";
    } else if (a == "#define") {
      w >> name >> value;
      if (core.count(name) != 0) return "#define " + name + " meets the core's";
      if (name == guard) continue;
      long long iv;
      double fv;
      if (!IntLiteral(value, &iv) && !FloatLiteral(value, &fv))
        return "#define " + name + " " + value + ": not a C literal";
      if (IntLiteral(value, &iv) && std::llabs(iv) > 2147483647LL)
        return "#define " + name + " " + value + ": beyond a 32-bit int";
    } else if (a == "#endif") {
      ++closed;
    } else if (a == "#include") {
      w >> value;
      if (value != "<stdint.h>") return "#include " + value;
    } else if (a == "static") {
      // static const TYPE name[N] = {v, ...};
      std::string cnst, type, decl;
      w >> cnst >> type >> decl;
      const size_t lb = decl.find('['), rb = decl.find(']');
      if (cnst != "const" || lb == std::string::npos || rb == std::string::npos)
        return "an array declaration not understood: " + line;
      name = decl.substr(0, lb);
      if (core.count(name) != 0) return name + " meets the core's";
      long long n = 0;
      if (!IntLiteral(decl.substr(lb + 1, rb - lb - 1), &n) || n < 1)
        return name + ": array size " + decl.substr(lb + 1, rb - lb - 1);
      const size_t ob = line.find('{'), cb = line.rfind("};");
      if (ob == std::string::npos || cb == std::string::npos || cb < ob)
        return name + ": initializer not closed";
      std::vector<std::string> items;
      std::stringstream body(line.substr(ob + 1, cb - ob - 1));
      for (std::string it; std::getline(body, it, ',');) {
        it.erase(0, it.find_first_not_of(' '));
        while (!it.empty() && it.back() == ' ') it.pop_back();
        items.push_back(it);
      }
      if (static_cast<long long>(items.size()) != n)
        return name + ": " + std::to_string(items.size()) + " values for [" + std::to_string(n) +
               "]";
      const bool is_phi = name.size() > 4 && name.compare(name.size() - 4, 4, "_phi") == 0;
      long long q15_sum = 0;
      for (const std::string& it : items) {
        if (type == "float") {
          double v;
          if (!FloatLiteral(it, &v)) return name + ": '" + it + "' is not a finite float literal";
        } else if (type == "int32_t") {
          long long v;
          if (!IntLiteral(it, &v)) return name + ": '" + it + "' is not an integer literal";
          if (std::llabs(v) > 2147483647LL) return name + ": " + it + " beyond int32_t";
          if (is_phi && q32 && !(v > 0)) return name + ": lag " + it + " outside (0, 2^31)";
          if (is_phi && q16 && !(v > 0 && v < 32768))
            return name + ": lag " + it + " outside (0, 2^15)";
          if (q16 && name.find("_w_q15") != std::string::npos) q15_sum += std::llabs(v);
        } else {
          return name + ": type " + type;
        }
      }
      // sum |w| < 1.9 in Q15, each weight rounded by at most a half
      if (2 * q15_sum > 2 * 62259 + n) return name + ": Q15 weights sum beyond 1.9 * 2^15";
      ++arrays;
    } else {
      return "a line not understood: " + line;
    }
  }
  if (opened != 1 || closed != 1) return "the include guard does not open and close once";
  if (arrays == 0) return "no array";
  return "";
}

}  // namespace xmr::testing
