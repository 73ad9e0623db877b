#include "xmrsim/io/files.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "xmrsim/common/errors.h"

namespace xmr::io {
namespace {

namespace fs = std::filesystem;

class FileIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("xmr_io_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const auto p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  std::string Message(const std::function<void()>& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return e.what();
    } catch (const IoError& e) {  // a place that cannot be written (status 1)
      return std::string("IoError: ") + e.what();
    }
    return "(no error)";
  }
  fs::path dir_;
};

TEST_F(FileIo, ReadsColumnsAndKeepsText) {
  const auto p = Write("a.csv", "# comment\nx, y ,note\n1,2,first\n\n3.5,-4e-3,second\n");
  const auto t = ReadCsv(p);
  ASSERT_EQ(t.header.size(), 3u);
  EXPECT_EQ(t.header[1], "y");
  EXPECT_EQ(t.Numeric("y")[1], -4e-3);
  EXPECT_EQ(t.rows[1][2], "second");
  EXPECT_EQ(t.line[1], 5u);
}

TEST_F(FileIo, ErrorsNameFileLineAndColumn) {
  const auto p = Write("bad.csv", "x,y\n1,2\n3,abc\n");
  EXPECT_EQ(Message([&] { ReadCsv(p).Numeric("y"); }),
            p + ":3: column 'y': 'abc' is not a number; expected a finite decimal value");
  const auto n = Write("nan.csv", "x,y\n1,nan\n");
  EXPECT_EQ(Message([&] { ReadCsv(n).Numeric("y"); }),
            n + ":2: column 'y': 'nan' is not finite; expected a finite decimal value");
  EXPECT_EQ(Message([&] { ReadCsv(p).Numeric("z"); }),
            p + ": missing column 'z' (columns found: x, y)");
  // A file of another kind given as a log is named as what it is.
  const auto js = Write("report.csv", "{\n  \"gain\": 0.7\n}\n");
  EXPECT_EQ(Message([&] { ReadCsv(js); }),
            js + ":1: this is JSON (a report or parameters file?), not a CSV log; expected a "
                 "header row such as x,y");
  const auto ym = Write("scenario.csv", "# a scenario\nname: x\nscale:\n  distance_mm: 1\n");
  EXPECT_EQ(Message([&] { ReadCsv(ym); }),
            ym + ":2: this is YAML or another 'key: value' text (a scenario?), not a CSV log; "
                 "expected a header row such as x,y");
  const auto h5 = Write("data.csv", std::string("\x89HDF\r\n\x1a\n", 8) + "rest");
  EXPECT_NE(Message([&] { ReadCsv(h5); }).find("this is an HDF5 file (name it .h5"),
            std::string::npos);
  // A number beyond a double's range is called what it is, at either end; a subnormal is read.
  const auto u = Write("under.csv", "x,y\n1,1e-400\n2,-1E+400\n3,4e-320\n");
  EXPECT_EQ(Message([&] { ReadCsv(u).Numeric("y"); }),
            u + ":2: column 'y': '1e-400' is a number too small for a double (below 4.9e-324 in "
                "magnitude); expected 0 or a value a double holds");
  const auto o = Write("over.csv", "x,y\n2,-1E+400\n");
  EXPECT_EQ(Message([&] { ReadCsv(o).Numeric("y"); }),
            o + ":2: column 'y': '-1E+400' is a number too large for a double (above 1.8e308 in "
                "magnitude); expected a finite value");
  EXPECT_EQ(ReadCsv(Write("sub.csv", "x,y\n3,4e-320\n")).Numeric("y")[0], 4e-320);
  const auto e = Write("empty.csv", "");
  EXPECT_EQ(Message([&] { ReadCsv(e); }), e + ": empty file; expected a header row and data rows");
  const auto r = Write("ragged.csv", "x,y\n1,2,3\n");
  EXPECT_EQ(Message([&] { ReadCsv(r); }), r + ":2: 3 cells; expected 2 as in the header");
  // An I/O failure is its own tier: xmr::IoError, carrying the path.
  const std::string none = (dir_ / "none.csv").string();
  try {
    ReadCsv(none);
    ADD_FAILURE() << "no exception";
  } catch (const IoError& err) {
    EXPECT_EQ(err.path(), none);
    EXPECT_EQ(std::string(err.what()), none + ": cannot open for reading");
  }
}

TEST_F(FileIo, AtomicWriteLeavesNothingOnFailure) {
  const auto out = (dir_ / "out.txt").string();
  EXPECT_THROW(WriteAtomically(out, false,
                               [](std::ostream& os) {
                                 os << "half";
                                 throw std::invalid_argument("boom");
                               }),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator{}), 0);
  WriteAtomically(out, false, [](std::ostream& os) { os << "full"; });
  std::ifstream in(out);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "full");
}

TEST_F(FileIo, RefusesToOverwriteSilently) {
  const auto p = Write("keep.csv", "precious");
  EXPECT_NE(
      Message([&] { CheckOutputPath(p, false); }).find("exists; not overwritten (pass --force"),
      std::string::npos);
  EXPECT_NO_THROW(CheckOutputPath(p, true));
  ::chmod(p.c_str(), 0444);
  EXPECT_EQ(Message([&] { CheckOutputPath(p, true); }),
            "IoError: " + p + ": exists and is read-only; not overwritten");
  EXPECT_EQ(Message([&] { CheckOutputPath(dir_.string(), true); }),
            dir_.string() + ": is a folder; expected a file path to write");
  const auto missing = (dir_ / "no" / "such.csv").string();
  EXPECT_EQ(Message([&] { CheckOutputPath(missing, false); }),
            "IoError: " + missing + ": cannot write: folder '" + (dir_ / "no").string() +
                "' does not exist");
}

// A name that another writer takes while this one writes (after the existence check, before
// the final step) is not replaced without --force: the other's file stays, nothing is left.
TEST_F(FileIo, ANameTakenWhileWritingIsNotReplaced) {
  const auto p = (dir_ / "out.csv").string();
  std::string err;
  try {
    WriteAtomically(p, false, [&](std::ostream& o) {
      o << "mine";
      std::ofstream(p) << "theirs";  // the other writer finishes first
    });
  } catch (const IoError& e) {
    err = e.what();
  }
  EXPECT_NE(err.find("exists now"), std::string::npos) << err;
  std::ifstream in(p);
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "theirs");
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);  // no temporary left
  // With --force the name is replaced, as asked.
  WriteAtomically(p, true, [](std::ostream& o) { o << "mine"; });
  std::ifstream again(p);
  std::getline(again, text);
  EXPECT_EQ(text, "mine");
}

// Outputs honour the umask, and a file replaced with --force keeps its mode.
TEST_F(FileIo, OutputsHonourTheUmaskAndAReplacedFilesMode) {
  auto mode = [](const std::string& path) {
    struct stat st {};
    ::stat(path.c_str(), &st);
    return st.st_mode & 07777;
  };
  const mode_t old = ::umask(077);
  const auto a = (dir_ / "private.csv").string();
  WriteAtomically(a, false, [](std::ostream& o) { o << "x"; });
  EXPECT_EQ(mode(a), 0600u);
  ::umask(022);
  const auto b = (dir_ / "shared.csv").string();
  WriteAtomically(b, false, [](std::ostream& o) { o << "x"; });
  EXPECT_EQ(mode(b), 0644u);
  ::chmod(a.c_str(), 0640);
  WriteAtomically(a, true, [](std::ostream& o) { o << "y"; });
  EXPECT_EQ(mode(a), 0640u);
  ::umask(old);
}

// A legal name of 254 bytes is written: its temporary name fits NAME_MAX too.
TEST_F(FileIo, ALongLegalNameIsWritten) {
  const auto p = (dir_ / (std::string(250, 'n') + ".csv")).string();
  EXPECT_NO_THROW(WriteAtomically(p, false, [](std::ostream& o) { o << "x"; }));
  EXPECT_TRUE(fs::exists(p));
}

// The duplicate-name check of a header is linear: a header of 150,000 names (under the 1 MB
// line limit) parses, and a repeated name is found and both columns named.
TEST_F(FileIo, AWideHeaderIsCheckedForDuplicatesOnce) {
  std::string header, row;
  for (int i = 0; i < 150000; ++i) {
    header += (i ? "," : "") + std::to_string(i);
    row += i ? ",1" : "1";
  }
  std::istringstream ok(header + "\n" + row + "\n");
  EXPECT_EQ(ParseCsv(ok, "wide.csv", 10, ',').header.size(), 150000u);
  std::istringstream dup(header + ",123456\n" + row + ",1\n");
  EXPECT_NE(Message([&] {
              ParseCsv(dup, "wide.csv", 10, ',');
            }).find("columns 123457 and 150001 are both named '123456'"),
            std::string::npos);
}

// A FIFO (or any non-regular file) given as an input is refused before it is opened: opening a
// FIFO for reading would block until a writer came, forever in a batch job.
TEST_F(FileIo, AFifoIsRefusedBeforeItIsOpened) {
  const auto fifo = (dir_ / "pipe.csv").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string e = Message([&] { ReadCsv(fifo); });
  EXPECT_EQ(e, fifo + ": is not a regular file (a FIFO, device or socket); expected a CSV file");
  EXPECT_NE(Message([&] {
              RequireRegularInput("/dev/zero", "a scenario file (YAML)");
            }).find("/dev/zero: is not a regular file"),
            std::string::npos);
  EXPECT_NO_THROW(RequireRegularInput((dir_ / "missing.csv").string(), "a CSV file"));
  EXPECT_NO_THROW(RequireRegularInput(Write("plain.csv", "x,y\n1,2\n"), "a CSV file"));
}

TEST_F(FileIo, DoublesRoundTrip) {
  for (double v : {0.1, 1.0 / 3.0, -2.5e-300, 359.99999999999994})
    EXPECT_EQ(std::stod(FormatDouble(v)), v);
}

TEST_F(FileIo, OutputFolderIsRemovedWhenAFailedCommandLeavesItEmpty) {
  const std::string made = (dir_ / "made").string(), kept = (dir_ / "kept").string();
  { OutputFolder f(made); }  // a command that failed: the folder it made goes again
  EXPECT_FALSE(fs::exists(made));
  {
    OutputFolder f(kept);
    f.Keep();
  }
  EXPECT_TRUE(fs::is_directory(kept));
  { OutputFolder f(kept); }  // it existed before: never removed
  EXPECT_TRUE(fs::is_directory(kept));
  {
    OutputFolder f(made);
    Write("made/partial.txt", "x");
  }  // not empty: a user's file is never removed
  EXPECT_TRUE(fs::exists(dir_ / "made" / "partial.txt"));
}

TEST_F(FileIo, CsvLimitsBomAndDuplicateColumns) {
  EXPECT_EQ(ReadCsv(Write("bom.csv", "\xEF\xBB\xBFx,y\n1,2\n")).header.front(), "x");
  EXPECT_THROW(ReadCsv(Write("dup.csv", "x,x\n1,2\n")), std::invalid_argument);
  EXPECT_THROW(ReadCsv(Write("rows.csv", "x\n1\n2\n3\n"), 2), std::invalid_argument);
  EXPECT_EQ(ReadCsv(Write("rows3.csv", "x\n1\n2\n3\n"), 3).rows.size(), 3u);
  EXPECT_THROW(ReadCsv(Write("line.csv", "x\n" + std::string(kMaxCsvLineBytes + 1, '1') + "\n")),
               std::invalid_argument);
  try {
    ReadCsv(Write("cut.csv", "x\n" + std::string(1000, 'a') + "\n")).Numeric("x");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_LT(std::string(e.what()).size(), 300u) << e.what();  // the path is long
  }
}

}  // namespace
}  // namespace xmr::io
