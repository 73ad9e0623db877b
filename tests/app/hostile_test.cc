// Hostile and faulty inputs through the command line (issue 16): each class of defect found by
// fuzzing and fault injection, with the promise every bad input must keep (one `xmrsim: error:`
// line naming the file and line, key or option; a non-zero exit; no output file; an existing
// output unchanged; no temporary file left).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>

#include "tests/app/cli_fixture.h"

extern char** environ;

namespace xmr::app {
namespace {

namespace fs = std::filesystem;
using cli_testing::Cli;
using cli_testing::Result;
using cli_testing::Slurp;

class Hostile : public Cli {
 protected:
  void Write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  // A calibrated parameters file, then edited by `edit`.
  std::string Params(const std::string& name,
                     const std::function<void(nlohmann::json&)>& edit) const {
    nlohmann::json j = {{"format", "xmrsim-lagging-domain"},
                        {"domains", 3},
                        {"phi", {1.0, 2.5, 4.5}},
                        {"w", {0.05, 0.04, 0.03}},
                        {"period", 360.0},
                        {"length", 9.0},
                        {"unit", "deg"},
                        {"model_input", "output"},
                        {"mode", "feed_output"},
                        {"source", "sweep.csv"}};
    edit(j);
    Write(name, j.dump(2));
    return P(name);
  }
  bool NoTemporaryFiles(const fs::path& dir) const {
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.path().filename().string().find(".tmp-") != std::string::npos ||
          e.path().filename().string().rfind(".plots-", 0) == 0)
        return false;
    return true;
  }
};

// Class 5: a ten-line alias bomb (8^9 map walks once expanded) hung the scenario reader; an
// unknown key whose value is an empty map was accepted silently.
TEST_F(Hostile, YamlAliasesUnknownMapsAndOddStructureAreRefused) {
  std::string bomb = "l0: &l0 {x: {}, y: {}}\n";
  for (int i = 1; i < 10; ++i) {
    bomb += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " {";
    for (int j = 0; j < 8; ++j)
      bomb += (j ? ", k" : "k") + std::to_string(j) + ": *l" + std::to_string(i - 1);
    bomb += "}\n";
  }
  Write("bomb.yaml", bomb);
  ExpectError("simulate " + P("bomb.yaml") + " -o " + P("b.h5"),
              "bomb.yaml:1: an anchor (&name) is not accepted", P("b.h5"));
  Write("alias.yaml", "scale:\n  distance_mm: 1.0\nhead: *x\n");
  ExpectError("simulate " + P("alias.yaml") + " -o " + P("b.h5"), "alias.yaml:3:", P("b.h5"));
  Write("unknown.yaml", "scale:\n  bogus: {}\n");
  ExpectError("simulate " + P("unknown.yaml") + " -o " + P("b.h5"),
              "unknown.yaml:2: unknown key 'scale.bogus'", P("b.h5"));
  Write("complex.yaml", "? [a, b]\n: 1\n");
  ExpectError("simulate " + P("complex.yaml") + " -o " + P("b.h5"),
              "complex.yaml:1: expected a key name", P("b.h5"));
  Write("two.yaml", "seed: 1\n---\nseed: 2\n");
  ExpectError("simulate " + P("two.yaml") + " -o " + P("b.h5"), "more than one YAML document",
              P("b.h5"));
  std::string deep = "a:\n";
  for (int i = 1; i < 12; ++i) deep += std::string(2 * i, ' ') + "a:\n";
  deep += std::string(24, ' ') + "b: 1\n";
  Write("deep.yaml", deep);
  ExpectError("simulate " + P("deep.yaml") + " -o " + P("b.h5"), "nested deeper than 8 levels",
              P("b.h5"));
}

// Class 4: motion generation in checked 64-bit arithmetic (a tiny step overflowed an int).
TEST_F(Hostile, MotionThatOverflowsIsRefused) {
  Write("tiny.yaml", "motion:\n  validation:\n    profile: constant\n    step_deg: 1e-300\n");
  ExpectError("simulate " + P("tiny.yaml") + " -o " + P("t.h5") + " --max-samples 1e12",
              "tiny.yaml", P("t.h5"));
  Write("sine.yaml",
        "motion:\n  validation:\n    profile: sinusoidal\n    cycles: 100000\n"
        "    step_deg: 1e-6\n");
  ExpectError("simulate " + P("sine.yaml") + " -o " + P("t.h5") + " --max-samples 1e12", "samples",
              P("t.h5"));
}

// Class 3: grain updates (samples x grains) are estimated before any work, like samples.
TEST_F(Hostile, WorkBeyondTheGrainStepLimitIsRefusedUpFront) {
  ExpectError("run -o " + P("out") + " --max-grain-steps 1e6", "grain updates (samples x grains",
              P("out"));
  ExpectError("calibrate " + P("cal.csv") + " --filter 1000000 -o " + P("p.json"),
              "--filter: Value 1000000 not in range", P("p.json"));
  ExpectError("hme " + P("val.csv") + " --max-samples 10", "more than 10 data rows", "");
}

// Class 6: parameter files are validated by meaning, and no output gets a non-finite value.
TEST_F(Hostile, ParameterFilesAreCheckedByMeaning) {
  const auto huge = Params("huge.json", [](nlohmann::json& j) { j["w"] = {1e308, 1e308, 0.1}; });
  ExpectError("compensate " + P("val.csv") + " --params " + huge + " -o " + P("o.csv"),
              "huge.json: sum |w_i| = inf; expected <= 16", P("o.csv"));
  Write("overflow.json", "{\n  \"format\": \"xmrsim-lagging-domain\",\n  \"w\": [1e999]\n}\n");
  ExpectError(
      "compensate " + P("val.csv") + " --params " + P("overflow.json") + " -o " + P("o.csv"),
      "overflow.json:3: not valid JSON", P("o.csv"));
  const auto typed = Params("typed.json", [](nlohmann::json& j) { j["w"] = "heavy"; });
  ExpectError("compensate " + P("val.csv") + " --params " + typed + " -o " + P("o.csv"),
              "typed.json: key 'w': expected an array of numbers, found string", P("o.csv"));
  const auto unit = Params("unit.json", [](nlohmann::json& j) { j["unit"] = "*/ evil"; });
  ExpectError("export-c " + unit + " -o " + P("h.h"), "key 'unit' is '*/ evil'", P("h.h"));
  const auto inv = Params("inv.json", [](nlohmann::json& j) {
    j["w"] = {0.6, 0.5, 0.1};
    j["mode"] = "inverse";
  });
  ExpectError("export-c " + inv + " -o " + P("h.h"), "inv.json: mode inverse:", P("h.h"));
}

// Class 7: every header export-c writes compiles, and what a format cannot hold is refused.
TEST_F(Hostile, ExportCRefusesWhatWrapsAndEveryHeaderCompiles) {
  const auto wide = Params("wide.json", [](nlohmann::json& j) { j["w"] = {1.5, -0.2, 0.1}; });
  ExpectError("export-c " + wide + " --format q32 -o " + P("h.h"), "does not fit Q31", P("h.h"));
  const auto tiny = Params("tiny.json", [](nlohmann::json& j) { j["phi"] = {1e-12, 2.5, 4.5}; });
  ExpectError("export-c " + tiny + " --format q32 -o " + P("h.h"), "rounds to 0", P("h.h"));
  ExpectError("export-c " + tiny + " --format q16 -o " + P("h.h"), "rounds to 0", P("h.h"));
  const auto denormal = Params("denormal.json", [](nlohmann::json& j) {
    j["phi"] = {1e-45, 2.5, 4.5};
  });
  ExpectError("export-c " + denormal + " -o " + P("h.h"), "outside the normal float range",
              P("h.h"));
  // Text that tried to end the comment and inject code.
  const auto evil = Params(
      "evil.json", [](nlohmann::json& j) { j["source"] = "log.csv */\n#error injected\n/*"; });
  std::ofstream(dir_ / "use.c") << "#include \"xmrsim/compensator/lagging_domain_core.h\"\n"
                                   "#include \"f.h\"\n#include \"q32.h\"\n#include \"q16.h\"\n"
                                   "int main(void) {\n"
                                   "  xmr_ld_f32 a; xmr_ld_q32 b; xmr_ld_q16 c;\n"
                                   "  return xmr_ld_f32_init(&a, F_N, f_phi, f_w, F_PERIOD) |\n"
                                   "         xmr_ld_q32_init(&b, Q32_N, q32_phi, q32_w_q31) |\n"
                                   "         xmr_ld_q16_init(&c, Q16_N, q16_phi, q16_w_q15);\n"
                                   "}\n";
  for (const std::string fmt : {"float", "q32", "q16"}) {
    const std::string name = fmt == "float" ? "f" : fmt;
    const auto r =
        Run("export-c " + evil + " --format " + fmt + " --name " + name + " -o " + P(name + ".h"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(Slurp(dir_ / (name + ".h")).find("\n#error"), std::string::npos);
  }
  const std::string cc = std::string(XMR_C_COMPILER) +
                         " -std=c99 -Wall -Wextra -pedantic -Werror -I" + XMR_INCLUDE_ROOT + " -I" +
                         dir_.string() + " " + P("use.c") + " -o " + P("use") + " 2>" + P("cc.txt");
  ASSERT_EQ(std::system(cc.c_str()), 0) << Slurp(dir_ / "cc.txt");
  EXPECT_EQ(std::system(P("use").c_str()), 0);
}

// Class 8: outputs that are not regular files, plots and folders of failed runs.
TEST_F(Hostile, OutputsAreRegularFilesAndFailedRunsLeaveNothing) {
  ExpectError("calibrate " + P("cal.csv") + " -o /dev/null --force",
              "/dev/null: exists and is not a regular file", "");
  struct stat st {};
  ASSERT_EQ(stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  ASSERT_EQ(mkfifo(P("fifo").c_str(), 0644), 0);
  ExpectError("calibrate " + P("cal.csv") + " -o " + P("fifo") + " --force", "not a regular file",
              "");
  // A run into a folder it creates, failing before any output: no folder is left.
  Write("bad.yaml", "scale:\n  distance_mm: -1\n");
  ExpectError("run " + P("bad.yaml") + " -o " + P("new_folder"), "bad.yaml:2", P("new_folder"));
  ExpectError("run -o " + P("new_folder") + " --max-samples 10", "limit is 10", P("new_folder"));
  EXPECT_TRUE(NoTemporaryFiles(dir_));
  // A second run into the same folder needs --force, plots included.
  ASSERT_EQ(Run("run -o " + P("runs") + " --quiet").code, 0);
  if (!fs::exists(dir_ / "runs" / "error_vs_position.png"))
    GTEST_SKIP() << "no plots here (matplotlib missing)";
  fs::remove(dir_ / "runs" / "report.json");
  fs::remove(dir_ / "runs" / "dataset.h5");
  ExpectError("run -o " + P("runs"), "runs/error_vs_position.png: exists; not overwritten", "");
  EXPECT_FALSE(fs::exists(dir_ / "runs" / "report.json"));
  EXPECT_TRUE(NoTemporaryFiles(dir_));
}

// Class 8: SIGTERM during a long simulation leaves no temporary file.
TEST_F(Hostile, SignalsRemoveTemporaryFiles) {
  Write("long.yaml", "motion:\n  validation:\n    moves: 5000\n");
  const std::string out = P("long.h5");
  std::vector<std::string> args = {XMRSIM_BINARY, "simulate", P("long.yaml"), "-o", out, "--quiet"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  bool seen = false;
  for (int i = 0; i < 400 && !seen; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    seen = !NoTemporaryFiles(dir_);
  }
  EXPECT_TRUE(seen) << "no temporary file appeared";
  kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  EXPECT_TRUE(NoTemporaryFiles(dir_));
  EXPECT_FALSE(fs::exists(out));
}

// Class 2: a full disk (a file-size limit here, a 1 MB tmpfs when root may mount one) keeps
// the existing file, removes the temporary one and gives one clear error, not a crash.
TEST_F(Hostile, FullDiskKeepsTheOldFile) {
  Write("old.h5", "the user's precious data");
  const std::string cmd = "bash -c \"trap '' XFSZ; ulimit -f 512; exec " +
                          std::string(XMRSIM_BINARY) + " simulate " + XMR_SOURCE_DIR +
                          "/scenarios/amr_default.yaml -o " + P("old.h5") + " --force --quiet\"";
  const std::string full = cmd + " >" + P("o.txt") + " 2>" + P("e.txt");
  const int status = std::system(full.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 1);  // a runtime failure, not bad input
  const std::string err = Slurp(dir_ / "e.txt");
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find("old.h5: not enough room to write"), std::string::npos) << err;
  EXPECT_EQ(Slurp(dir_ / "old.h5"), "the user's precious data");
  EXPECT_TRUE(NoTemporaryFiles(dir_));

  const fs::path mnt = dir_ / "tmpfs";
  fs::create_directories(mnt);
  if (geteuid() != 0 || mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=1m") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (not root); the file-size limit case ran";
  std::ofstream(mnt / "old.h5") << "kept";
  const std::string t = std::string(XMRSIM_BINARY) + " simulate " + XMR_SOURCE_DIR +
                        "/scenarios/amr_default.yaml -o " + (mnt / "old.h5").string() +
                        " --force --quiet >" + P("o.txt") + " 2>" + P("e.txt");
  const int s2 = std::system(t.c_str());
  const std::string err2 = Slurp(dir_ / "e.txt"), kept = Slurp(mnt / "old.h5");
  const bool clean = NoTemporaryFiles(mnt);
  umount(mnt.c_str());
  EXPECT_TRUE(WIFEXITED(s2) && WEXITSTATUS(s2) == 1) << s2;
  EXPECT_EQ(std::count(err2.begin(), err2.end(), '\n'), 1) << err2;
  EXPECT_NE(err2.find("not enough room to write"), std::string::npos) << err2;
  EXPECT_EQ(kept, "kept");
  EXPECT_TRUE(clean);
}

// compensate -o LOG.h5 checks for room before HDF5 writes, as simulate and run do: a file-size
// limit keeps the old file and gives one line, no HDF5 error stack.
TEST_F(Hostile, CompensateToHdf5ChecksForRoomFirst) {
  std::string csv = "x,y\n";
  for (int k = 0; k < 60000; ++k) {
    const double x = std::fmod(0.05 * k, 360.0);
    csv += std::to_string(x) + "," + std::to_string(x) + "\n";
  }
  Write("long.csv", csv);
  const std::string params = Params("p.json", [](nlohmann::json&) {});
  Write("old.h5", "the user's precious data");
  const std::string cmd = "bash -c \"trap '' XFSZ; ulimit -f 512; exec " +
                          std::string(XMRSIM_BINARY) + " compensate " + P("long.csv") +
                          " --params " + params + " -o " + P("old.h5") + " --force\"";
  const int status = std::system((cmd + " >" + P("o.txt") + " 2>" + P("e.txt")).c_str());
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = Slurp(dir_ / "e.txt");
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find("old.h5: not enough room to write"), std::string::npos) << err;
  EXPECT_EQ(Slurp(dir_ / "old.h5"), "the user's precious data");
  EXPECT_TRUE(NoTemporaryFiles(dir_));
}

// Every error is one line: a newline or ESC in a file name (or a unit, a CSV cell) is escaped
// in the message, not echoed raw.
TEST_F(Hostile, ErrorsStayOnOneLineWhateverANameHolds) {
  const std::string name = P("bad\nname\x1b[31m.csv");
  const Result r = Run("hme '" + name + "'");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bad\\nname\\x1b[31m.csv"), std::string::npos) << r.err;
}

// Starts `command` through the shell as its own process (exec, so the pid is xmrsim's).
pid_t Start(const std::string& command) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Waits up to `seconds` for `path` to exist.
bool AppearsWithin(const fs::path& path, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(path)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// A signal while the plot script runs ends the script and removes its scratch folder; a signal
// while a run simulates removes the output folder it created (empty once its temporary file
// is gone).
TEST_F(Hostile, ASignalEndsThePlotChildAndRemovesWhatTheCommandCreated) {
  const fs::path tools = dir_ / "tools";
  fs::create_directories(tools);
  std::ofstream(tools / "plot_run.py")
      << "import os, sys, time\nopen(os.path.join(sys.argv[-2], '..', 'child.pid'), 'w')"
         ".write(str(os.getpid()))\ntime.sleep(120)\n";
  const fs::path out = dir_ / "run";
  const pid_t xmrsim =
      Start("env XMRSIM_TOOLS_DIR=" + tools.string() + " " + std::string(XMRSIM_BINARY) +
            " run -o " + out.string() + " >/dev/null 2>&1");
  ASSERT_TRUE(AppearsWithin(out / "child.pid", 120)) << "the plot script never started";
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the pid written whole
  const pid_t child = std::stoi(Slurp(out / "child.pid"));
  kill(xmrsim, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(xmrsim, &status, 0), xmrsim);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  EXPECT_NE(kill(child, 0), 0) << "the plot script " << child << " still runs";
  if (kill(child, 0) == 0) kill(child, SIGKILL);
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".plots-"), std::string::npos) << e.path();
  EXPECT_TRUE(fs::exists(out / "report.json"));  // what was finished stays

  const fs::path fresh = dir_ / "fresh";
  const pid_t run = Start(std::string(XMRSIM_BINARY) + " run " + XMR_SOURCE_DIR +
                          "/scenarios/tmr_default.yaml -o " + fresh.string() + " >/dev/null 2>&1");
  ASSERT_TRUE(AppearsWithin(fresh, 30));
  kill(run, SIGTERM);
  ASSERT_EQ(waitpid(run, &status, 0), run);
  if (WIFSIGNALED(status)) {  // else it had finished already: nothing to check
    EXPECT_FALSE(fs::exists(fresh)) << "the output folder the interrupted run created is left";
  }
}

// A sweep whose first checkpoint write fails (a full disk; a file-size limit of 0 here) leaves
// neither a checkpoint nor the folder it made: a plain rerun then goes ahead. A 0-byte
// checkpoint that an earlier version left is resumed as holding no point.
TEST_F(Hostile, ASweepThatCannotWriteItsCheckpointLeavesNothing) {
  const std::string sweep = std::string(XMRSIM_BINARY) + " sweep " + XMR_SOURCE_DIR +
                            "/scenarios/amr_default.yaml --set scale.distance_mm=1.0:1.2:2 -q -o ";
  // The limit on xmrsim alone: its error goes through a pipe to a writer outside the limit.
  std::ofstream(P("full.sh")) << "trap '' XFSZ\n( ulimit -f 0; exec " << sweep << P("sw")
                              << " ) 2>&1 >/dev/null | cat > " << P("e.txt")
                              << "\nexit ${PIPESTATUS[0]}\n";
  const int status = std::system(("bash " + P("full.sh")).c_str());
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = Slurp(dir_ / "e.txt");
  EXPECT_NE(err.find("checkpoint"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(P("sw"))) << "the folder the failed sweep made is left";
  EXPECT_EQ(std::system((sweep + P("sw") + " >/dev/null 2>&1").c_str()), 0);
  EXPECT_TRUE(fs::exists(P("sw") + "/sweep.csv"));
  fs::create_directories(P("old"));
  std::ofstream(P("old") + "/sweep_checkpoint_0.csv");  // 0 bytes
  EXPECT_EQ(std::system((sweep + P("old") + " --resume >/dev/null 2>&1").c_str()), 0);
  EXPECT_TRUE(fs::exists(P("old") + "/sweep.csv"));
}

// Class 9: messages that name the file and line, key or option.
TEST_F(Hostile, MessagesNameWhatIsWrong) {
  // Excel's byte-order mark is dropped; duplicate columns are refused.
  const std::string log = Slurp(dir_ / "val.csv");
  Write("bom.csv", "\xEF\xBB\xBF" + log);
  EXPECT_EQ(Run("hme " + P("bom.csv")).code, 0);
  Write("dup.csv", "x,y,x\n1,2,3\n2,3,4\n3,4,5\n");
  ExpectError("hme " + P("dup.csv"), "dup.csv:1: columns 1 and 3 are both named 'x'", "");
  Write("long.csv", "x,y\n1," + std::string(500000, '7') + "z\n");
  const auto r = Run("hme " + P("long.csv"));
  EXPECT_NE(r.code, 0);
  EXPECT_LT(r.err.size(), 300u) << "a bad cell is echoed in full";
  ExpectError("hme " + P("val.csv") + " --period -5", "--period: '-5'; expected a finite", "");
  ExpectError("hme " + P("val.csv") + " --period inf", "--period: 'inf'", "");
  ExpectError("suitability " + P("cal.csv") + " --max-spread nan", "--max-spread: 'nan'", "");
  ExpectError("calibrate " + P("cal.csv") + " --domains abc -o " + P("p.json"), "--domains",
              P("p.json"));
  ExpectError("calibrate " + P("cal.csv") + " -o " + P("p.json") + " --no-such-option",
              "--no-such-option", P("p.json"));
  // y = x: no hysteresis, and no "inf%".
  Write("flat.csv", "x,y\n");
  {
    std::ofstream f(dir_ / "flat.csv");
    f << "x,y\n";
    for (int k = 0; k <= 400; ++k) f << k << "," << k << "\n";
    for (int k = 399; k >= 0; --k) f << k << "," << k << "\n";
  }
  const auto flat = Run("suitability " + P("flat.csv"));
  EXPECT_EQ(flat.out.find("inf"), std::string::npos) << flat.out;
  EXPECT_NE(flat.out.find("no hysteresis"), std::string::npos) << flat.out;
  // A held-out log's fault is reported as the held-out log's.
  Write("short.csv", "x,y\n1,1\n2,2\n");
  ExpectError(
      "calibrate " + P("cal.csv") + " --refine --holdout " + P("short.csv") + " -o " + P("p.json"),
      "short.csv (--holdout)", P("p.json"));
}

}  // namespace
}  // namespace xmr::app

namespace xmr::app {
namespace {

using cli_testing::Cli;

// The tables of exit statuses (the README's and docs/reference/exit_statuses.md): every status
// each lists, and an example of each row run here with the status the table gives it.
class ExitStatus : public Cli {};

TEST_F(ExitStatus, EveryRowOfTheReadmesTable) {
  for (const char* page : {"/README.md", "/docs/reference/exit_statuses.md"}) {
    std::ifstream readme(std::string(XMR_SOURCE_DIR) + page);
    std::set<int> documented;
    for (std::string line; std::getline(readme, line);)
      if (line.size() > 4 && line.rfind("| ", 0) == 0 && std::isdigit(line[2]) && line[3] == ' ' &&
          line.find("| `xmrsim") != std::string::npos)
        documented.insert(line[2] - '0');
    EXPECT_EQ(documented, (std::set<int>{0, 1, 2, 3, 4})) << page;
  }
  // Fixtures: a parameters file, a log without y, a monotonic log, an existing output.
  ASSERT_EQ(Run("calibrate " + P("cal.csv") + " -o " + P("p.json")).code, 0);
  std::ofstream(dir_ / "no_y.csv") << "time_s,x\n0,1\n1,2\n";
  {
    std::ofstream m(dir_ / "monotonic.csv");
    m << "x,y\n";
    for (int k = 0; k <= 720; ++k) m << k << "," << k + 0.1 << "\n";
  }
  std::ofstream(dir_ / "existing.json") << "{}";
  std::ofstream(dir_ / "a_file") << "x";
  const std::string p = P("p.json");
  const std::vector<std::pair<int, std::string>> rows = {
      {0, "hme " + P("val.csv")},
      {0, "run --json"},
      {1, "hme " + P("missing.csv")},
      {1, "calibrate " + P("cal.csv") + " -o " + P("no/such/folder/p.json")},
      {1, "compensate " + P("val.csv") + " --params " + p + " -o " + P("no/such/c.csv")},
      {1, "export-c " + p + " -o " + P("no/such/p.h")},
      {1, "run -o " + P("a_file") + "/job"},
      {1, "simulate " + std::string(XMR_SOURCE_DIR) + "/scenarios/amr_default.yaml -o " +
              P("no/such/d.h5")},
      {2, "run -j 0"},
      {2, "run --set compensator.filter=100001"},
      {2, "hme " + P("no_y.csv")},
      {2, "calibrate " + P("cal.csv") + " -o " + P("existing.json")},
      {3, "calibrate " + P("monotonic.csv") + " -o " + P("m.json")},
      {4, "run -q --expect-gain 90"},
  };
  std::set<int> exercised;
  for (const auto& [status, args] : rows) {
    const Result r = Run(args);
    EXPECT_EQ(r.code, status) << "xmrsim " << args << "\n" << r.err;
    if (status != 0) {
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
      EXPECT_EQ(r.err.rfind("xmrsim: ", 0), 0u) << args << ": " << r.err;
    }
    exercised.insert(status);
  }
  EXPECT_EQ(exercised, (std::set<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(Slurp(dir_ / "existing.json"), "{}");  // not overwritten
}

}  // namespace
}  // namespace xmr::app

namespace xmr::app {
namespace {

// Message classes: each names the file it comes from and what would be accepted.
TEST_F(Hostile, MessagesNameTheFileAndWhatWouldBeAccepted) {
  // An inverse-mode model whose weights sum to nearly 1: its exact inverse is no model, and the
  // message says so, with the forward model's sum, not only the inverse's 1e8.
  const std::string inv = Params("inv.json", [](nlohmann::json& j) {
    j["mode"] = "inverse";
    j["w"] = {0.33333333, 0.33333333, 0.33333333};
  });
  ExpectError("compensate " + P("val.csv") + " --params " + inv + " -o " + P("c.csv"),
              inv +
                  ": mode inverse: InverseOf: the exact inverse of this model (total weight "
                  "0.99999999)",
              P("c.csv"));
  ExpectError("export-c " + inv + " -o " + P("inv.h"), inv + ": mode inverse:", P("inv.h"));
  // A schedule whose sets hold a position model's modulation: refused naming the key.
  const std::string base = std::string(XMR_SOURCE_DIR) + "/tests/firmware/params_schedule.json";
  nlohmann::json s = nlohmann::json::parse(Slurp(base));
  s["schedule"]["sets"][1]["modulation"] = {{"order", 2}};
  Write("mod.json", s.dump());
  ExpectError("export-c " + P("mod.json") + " -o " + P("mod.h"),
              P("mod.json") +
                  ": key 'schedule.sets[1].modulation': a schedule's sets are plain "
                  "models",
              P("mod.h"));
  // 64 geometric sets resampled at 4 per interval: too many for the core, with the hint.
  nlohmann::json big = nlohmann::json::parse(Slurp(base));
  nlohmann::json sets = nlohmann::json::array();
  for (int k = 0; k < 64; ++k) {
    nlohmann::json e = big["schedule"]["sets"][k % 3];
    e["value"] = 0.01 + 0.001 * k;
    sets.push_back(e);
  }
  big["schedule"]["sets"] = sets;
  Write("s64.json", big.dump());
  ExpectError("export-c " + P("s64.json") + " -o " + P("s64.h"),
              P("s64.json") + ": its geometric schedule of 64 sets", P("s64.h"));
  EXPECT_NE(Run("export-c " + P("s64.json") + " -o " + P("s64.h")).err.find("--resample 1"),
            std::string::npos);
  EXPECT_EQ(Run("export-c " + P("s64.json") + " --resample 1 -o " + P("s64.h")).code, 0);
  // A log in degrees (2 deg steps) read as radians: its steps are a third of the period.
  std::vector<double> x, y;
  for (int k = 0; k <= 1080; k += 2) x.push_back(k), y.push_back(k + 0.05);
  for (int k = 1078; k >= 0; k -= 2) x.push_back(k), y.push_back(k - 0.05);
  WriteLog("deg.csv", x, y);
  ExpectError("hme " + P("deg.csv") + " --unit rad", "is the log in another unit than rad?", "");
  ExpectError("calibrate " + P("deg.csv") + " --unit rad -o " + P("r.json"),
              P("deg.csv") + ": column 'x' steps by", P("r.json"));
  EXPECT_EQ(Run("hme " + P("deg.csv")).code, 0);  // in its own unit it reads
}

}  // namespace
}  // namespace xmr::app
