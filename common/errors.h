#pragma once
// The project's error tiers (see docs/architecture.md):
//  1. Bad user input (a scenario key, a CSV cell, an option): std::invalid_argument whose message
//     names the file and line, key or option, and the expected value.
//  2. I/O failures (a file that cannot be opened, read, written or renamed): xmr::IoError, which
//     carries the path.
//     A well-formed log whose content cannot be calibrated (no turn, a plateau that never
//     settles): xmr::NotCalibratable, an std::invalid_argument that the command line ends with
//     status 3 (not compensable) instead of 2.
//  3. Broken invariants (programmer errors): XMR_ASSERT, which aborts with the condition, file
//     and line; never a user message. Hot loops use plain assert().

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>

namespace xmr {

class IoError : public std::runtime_error {
 public:
  IoError(std::string path, const std::string& what)
      : std::runtime_error(path + ": " + what), path_(std::move(path)) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

class NotCalibratable : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

[[noreturn]] inline void AssertionFailed(const char* cond, const char* file, int line) {
  std::fprintf(stderr, "xmrsim: internal error: %s failed at %s:%d\n", cond, file, line);
  std::abort();
}

}  // namespace xmr

#define XMR_ASSERT(cond) \
  ((cond) ? static_cast<void>(0) : ::xmr::AssertionFailed(#cond, __FILE__, __LINE__))
