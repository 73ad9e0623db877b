#pragma once
// The command-line test fixture: a folder with a small calibration sweep and validation log
// (cal.csv, val.csv), the xmrsim binary run as a user would, and the check every bad input must
// pass (non-zero exit, one `xmrsim: error:` line, no output file, no temporary file left).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/example_log.h"
#include "xmrsim/common/format.h"

namespace xmr::app::cli_testing {

namespace fs = std::filesystem;
using xmr::testing::ExampleLogOptions;
using xmr::testing::MakeExampleLog;

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string out, err;
};

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("xmr_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ExampleLogOptions o;
    o.harmonic2_deg = 0.3;
    o.noise_deg = 0.001;
    o.step_deg = 0.1;
    o.validation_moves = 12;
    const auto log = MakeExampleLog(o);
    WriteLog("cal.csv", log.cal_x, log.cal_y);
    WriteLog("val.csv", log.val_x, log.val_y);
  }
  void TearDown() override { fs::remove_all(dir_); }

  void WriteLog(const std::string& name, const std::vector<double>& x,
                const std::vector<double>& y) {
    std::ofstream f(dir_ / name);
    f << "time_s,x,y\n";
    for (size_t k = 0; k < x.size(); ++k)
      f << k * 1e-3 << "," << FormatDouble(x[k]) << "," << FormatDouble(y[k]) << "\n";
  }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }

  Result Run(const std::string& args) const {
    const auto out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = std::string(XMRSIM_BINARY) + " " + args + " >" + out.string() + " 2>" +
                            err.string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    Result r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
    fs::remove(out);
    fs::remove(err);
    return r;
  }
  // A bad input: non-zero exit, one line on stderr containing `expect`, and no output file.
  void ExpectError(const std::string& args, const std::string& expect,
                   const std::string& output) const {
    const auto r = Run(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.err.find(expect), std::string::npos) << "stderr: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    if (!output.empty()) {
      EXPECT_FALSE(fs::exists(output)) << output;
    }
    for (const auto& e : fs::directory_iterator(dir_)) {
      EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos)
          << "temporary file left: " << e.path();
    }
  }
  fs::path dir_;
};

}  // namespace xmr::app::cli_testing
