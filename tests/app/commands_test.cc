// The subcommands called as library functions (what the command line runs after parsing).
#include "app/commands.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/format.h"
#include "compensator/calibration.h"
#include "io/params_json.h"
#include "tests/support/example_log.h"
#include "tests/support/fixtures.h"

namespace xmr::app {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `compensate` takes the blocked batch path for long logs; its file is the per-sample one, byte
// for byte, on one thread and on several.
TEST(Commands, CompensateWritesTheSameFileOnTheBatchPath) {
  const fs::path dir = fs::temp_directory_path() / ("xmr_cmd_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::ExampleLogOptions o;
  o.harmonic2_deg = 0.2;
  o.noise_deg = 0.002;
  o.step_deg = 0.05;
  o.validation_moves = 60;  // several blocks of the batch path on every thread count
  const auto log = testing::MakeExampleLog(o);
  ASSERT_GT(log.val_y.size(), 20000u);
  {
    std::ofstream f(dir / "val.csv");
    f << "x,y\n";
    for (size_t k = 0; k < log.val_x.size(); ++k)
      f << FormatDouble(log.val_x[k]) << "," << FormatDouble(log.val_y[k]) << "\n";
  }
  io::StoredParams sp;
  sp.params = testing::TypicalTruth();
  sp.length = 14.0;
  {
    std::ofstream f(dir / "params.json");
    f << io::ParamsToJson(sp, nullptr);
  }
  std::ostringstream msg;
  std::string reference;
  for (const auto& [threads, min_batch] :
       std::vector<std::pair<int, size_t>>{{1, SIZE_MAX}, {1, 1}, {2, 1}, {3, 1000}}) {
    CompensateCommand c;
    c.input = (dir / "val.csv").string();
    c.params = (dir / "params.json").string();
    c.output = (dir / ("out_" + std::to_string(threads) + "_" + std::to_string(min_batch) + ".csv"))
                   .string();
    c.threads = threads;
    c.batch_min_samples = min_batch;
    ASSERT_EQ(RunCompensate(c, msg), 0);
    const std::string text = Slurp(c.output);
    if (reference.empty()) {
      reference = text;  // the per-sample path
      EXPECT_GT(reference.size(), 500000u);
    } else {
      EXPECT_TRUE(text == reference) << "threads " << threads << ", min batch " << min_batch;
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace xmr::app
