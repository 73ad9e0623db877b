#pragma once
// The one thread loop of the project. Work is split by index, never by timing, so that results
// do not depend on the number of threads or on scheduling; the caller reduces in index order.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

namespace xmr {

// A worker thread the system would not start: an error of the run (exit status 1), not of input.
class ThreadStartError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// body(begin, end) on `threads` contiguous ranges of [0, n) (fewer when n is small). The first
// exception thrown by a body is rethrown after every thread has joined.
template <typename F>
void ParallelFor(size_t n, int threads, F&& body) {
  const size_t t =
      std::max<size_t>(1, std::min<size_t>(static_cast<size_t>(std::max(1, threads)), n));
  if (t == 1) {
    if (n > 0) body(size_t{0}, n);
    return;
  }
  std::exception_ptr error;
  std::mutex m;
  std::vector<std::thread> pool;
  pool.reserve(t);
  for (size_t i = 0; i < t; ++i) {
    try {
      pool.emplace_back([&, i] {
        try {
          body(n * i / t, n * (i + 1) / t);
        } catch (...) {
          std::lock_guard<std::mutex> lock(m);
          if (!error) error = std::current_exception();
        }
      });
    } catch (const std::system_error& e) {  // the system refused a thread (limits, memory)
      for (auto& th : pool) th.join();
      throw ThreadStartError("cannot start thread " + std::to_string(i + 1) + " of " +
                             std::to_string(t) + " (" + e.what() +
                             "); expected fewer threads (-j, threads=) or higher process limits");
    }
  }
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

// item(i) for every i in [0, n), handed out one at a time to `threads` workers (for items of
// uneven cost, such as the points of a sweep). Exceptions as in ParallelFor.
template <typename F>
void ParallelForEach(size_t n, int threads, F&& item) {
  std::atomic<size_t> next{0};
  ParallelFor(static_cast<size_t>(std::max(1, threads)), threads, [&](size_t, size_t) {
    for (size_t i = next++; i < n; i = next++) item(i);
  });
}

}  // namespace xmr
