// Sweep throughput over ranks and threads: a 16-point lot of amr_default run by the xmrsim
// binary (`mpirun -n R xmrsim sweep ... -j T`, or the plain binary for one rank), timed from
// spawn to exit, as points per second and as a ratio to 1 rank x 1 thread in the same run.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

extern char** environ;

namespace {

constexpr int kPoints = 16;
double g_one_by_one_s = 0;  // the baseline of this run

bool Spawn(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  int status = 0;
  const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 && waitpid(pid, &status, 0) == pid && WIFEXITED(status) &&
         WEXITSTATUS(status) == 0;
}

void BM_Sweep(benchmark::State& state) {  // range(0): ranks, range(1): threads per rank
  const int ranks = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
#ifndef XMR_MPIEXEC
  if (ranks > 1) {
    state.SkipWithError("built without MPI");
    return;
  }
#endif
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 1);
  const auto dir = std::filesystem::temp_directory_path() / "xmr_sweep_bench";
  double total = 0;
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    std::vector<std::string> a;
#ifdef XMR_MPIEXEC
    if (ranks > 1) a = {XMR_MPIEXEC, "-n", std::to_string(ranks)};
#endif
    const std::vector<std::string> cmd = {XMR_BINARY,
                                          "-q",
                                          "sweep",
                                          std::string(XMR_SOURCE_DIR) + "/scenarios/amr_lot.yaml",
                                          "--sample",
                                          "scale.distance_mm=normal(1.3,0.15)",
                                          "--count",
                                          std::to_string(kPoints),
                                          "-j",
                                          std::to_string(threads),
                                          "-o",
                                          dir.string(),
                                          "--plot-format",
                                          "svg"};
    a.insert(a.end(), cmd.begin(), cmd.end());
    const auto t0 = std::chrono::steady_clock::now();
    if (!Spawn(a)) {
      state.SkipWithError("the sweep failed");
      return;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(s);
    total += s;
  }
  const double per = total / static_cast<double>(state.iterations());
  if (ranks == 1 && threads == 1) g_one_by_one_s = per;
  state.counters["points_per_s"] = kPoints / per;
  if (g_one_by_one_s > 0) state.counters["speedup_vs_1x1"] = g_one_by_one_s / per;
}

// 1 x 1 first: the baseline of the ratios.
BENCHMARK(BM_Sweep)
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({2, 1})
    ->Args({2, 2})
    ->ArgNames({"ranks", "threads"})
    ->Unit(benchmark::kSecond)
    ->Iterations(2)
    ->UseManualTime();

}  // namespace

BENCHMARK_MAIN();
