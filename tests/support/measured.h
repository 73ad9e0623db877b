#pragma once
// A number a test measures and the documentation quotes. `Measured("gain_k4", g)` records it
// as the running test's property (gtest's --gtest_output=json), where tools/doc_numbers.py reads
// it to rewrite the page's generated part; the test's own assertions bound the same value.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace xmr::testing {

inline void Measured(const std::string& name, double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  ::testing::Test::RecordProperty(name, text);
}

}  // namespace xmr::testing
