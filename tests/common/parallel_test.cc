// The one thread loop: a thread the system will not start is an error that says so (the run
// ends with status 1), never std::terminate.
#include "xmrsim/common/parallel.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <string>

namespace xmr {
namespace {

#if defined(__SANITIZE_ADDRESS__)
#define XMR_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define XMR_UNDER_ASAN 1
#endif
#endif

// The virtual memory this process maps now [bytes] (Linux /proc/self/statm, pages).
size_t MappedBytes() {
  std::ifstream statm("/proc/self/statm");
  size_t pages = 0;
  statm >> pages;
  return pages * static_cast<size_t>(sysconf(_SC_PAGESIZE));
}

TEST(ParallelFor, AThreadThatCannotStartIsAnErrorNotATerminate) {
#ifdef XMR_UNDER_ASAN
  GTEST_SKIP() << "an address-space limit does not apply under AddressSanitizer's shadow memory";
#else
  // In a child: the address space limited to what it maps now plus 48 MB, so that of 64 threads
  // (8 MB of stack each) only a few can start.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const rlim_t limit = MappedBytes() + (48u << 20);
    const rlimit rl{limit, limit};
    if (setrlimit(RLIMIT_AS, &rl) != 0) _exit(3);
    std::atomic<size_t> done{0};
    try {
      ParallelFor(64, 64, [&](size_t b, size_t e) { done += e - b; });
    } catch (const ThreadStartError& e) {
      const std::string what = e.what();
      _exit(what.find("cannot start thread") != std::string::npos ? 0 : 4);
    } catch (...) {
      _exit(5);
    }
    _exit(6);  // every thread started: the limit did not bite
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died of signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << "3: setrlimit failed, 4: wrong message, 5: another "
                                       "exception, 6: every thread started";
#endif
}

// Work is split by index: the same ranges for any number of threads, each index once.
TEST(ParallelFor, EveryIndexOnceForAnyThreadCount) {
  for (int threads : {1, 2, 3, 7}) {
    std::vector<std::atomic<int>> hits(101);
    ParallelFor(hits.size(), threads, [&](size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) ++hits[i];
    });
    for (const auto& h : hits) EXPECT_EQ(h.load(), 1) << threads;
  }
}

}  // namespace
}  // namespace xmr
