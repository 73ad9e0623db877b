#include "xmrsim/io/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <unordered_map>

#include "xmrsim/common/errors.h"

namespace xmr::io {
namespace {

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

// RFC 4180 cells: a cell in double quotes may hold the delimiter and "" for a quote; spaces
// around a cell are dropped. A quoted cell that does not close on its line is refused.
std::vector<std::string> SplitCsvLine(const std::string& line, char delimiter,
                                      const std::string& path, size_t no) {
  std::vector<std::string> cells;
  std::string cur;
  bool quoted = false, was_quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"' && Trim(cur).empty()) {
      quoted = was_quoted = true;
      cur.clear();
    } else if (c == delimiter) {
      cells.push_back(was_quoted ? cur : Trim(cur));
      cur.clear();
      was_quoted = false;
    } else if (!(was_quoted && (c == ' ' || c == '\t' || c == '\r'))) {
      cur += c;
    }
  }
  if (quoted)
    throw std::invalid_argument(path + ":" + std::to_string(no) +
                                ": a quoted cell does not end on its line; expected one row per "
                                "line");
  cells.push_back(was_quoted ? cur : Trim(cur));
  return cells;
}

// "x [deg]" -> name "x", unit "deg"; a header cell without brackets has no unit.
void SplitUnit(std::string* cell, std::string* unit) {
  unit->clear();
  if (cell->size() < 3 || cell->back() != ']') return;
  const auto open = cell->rfind('[');
  if (open == std::string::npos || open == 0) return;
  *unit = Trim(cell->substr(open + 1, cell->size() - open - 2));
  *cell = Trim(cell->substr(0, open));
}

// One line of at most `max` bytes (without the newline); false at the end of the stream.
bool ReadBoundedLine(std::istream& in, std::string* line, size_t max, const std::string& path,
                     size_t no) {
  line->clear();
  std::streambuf* sb = in.rdbuf();
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) return !line->empty();
    if (c == '\n') return true;
    if (line->size() >= max)
      throw std::invalid_argument(path + ":" + std::to_string(no) + ": a line longer than " +
                                  std::to_string(max) + " bytes; expected CSV rows of numbers");
    line->push_back(static_cast<char>(c));
  }
}

// The temporary files of the atomic writers, removed by the signal handler. Fixed storage and
// lock-free slots: a handler may only call async-signal-safe functions (unlink, raise).
constexpr int kTempSlots = 64;
constexpr size_t kTempPathMax = 4096;
char g_temp_path[kTempSlots][kTempPathMax];
std::atomic<int> g_temp_state[kTempSlots];  // 0 free, 1 being filled, 2 live

// A free slot of (paths, state) claimed for `path`; -1 when none is free (more than 64 at once:
// that one is not cleaned up on a signal) or the path is too long.
int Claim(char (*paths)[kTempPathMax], std::atomic<int>* state, const std::string& path) {
  if (path.size() >= kTempPathMax) return -1;
  for (int i = 0; i < kTempSlots; ++i) {
    int expect = 0;
    if (state[i].compare_exchange_strong(expect, 1)) {
      std::memcpy(paths[i], path.c_str(), path.size() + 1);
      state[i].store(2);
      return i;
    }
  }
  return -1;
}

int RegisterTemp(const std::string& path) { return Claim(g_temp_path, g_temp_state, path); }

void UnregisterTemp(int slot) {
  if (slot >= 0) g_temp_state[slot].store(0);
}

// Folders a command made and will remove if it fails (an output folder it created, a plot's
// scratch folder), and the one child process it waits for: the same fixed, lock-free storage.
char g_dir_path[kTempSlots][kTempPathMax];
std::atomic<int> g_dir_state[kTempSlots];
std::atomic<pid_t> g_child{0};

extern "C" void RemoveTempsAndDie(int sig) {
  // The child first (a plot script): ended and reaped, so that it writes nothing more.
  const pid_t child = g_child.load();
  if (child > 0) {
    kill(child, SIGTERM);
    int status = 0;
    waitpid(child, &status, 0);
  }
  for (int i = 0; i < kTempSlots; ++i)
    if (g_temp_state[i].load() == 2) unlink(g_temp_path[i]);
  // Folders last, the latest first (a scratch folder inside an output folder); rmdir removes
  // only an empty one, so nothing a user keeps is touched.
  for (int i = kTempSlots; i-- > 0;)
    if (g_dir_state[i].load() == 2) rmdir(g_dir_path[i]);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

// An echoed cell or value: at most ~80 characters.
std::string Cut(const std::string& t) {
  return t.size() <= 80 ? t : t.substr(0, 77) + "... (" + std::to_string(t.size()) + " bytes)";
}

}  // namespace

std::string Echo(const std::string& text) { return Cut(text); }

int RegisterTempFile(const std::string& path) { return RegisterTemp(path); }
void UnregisterTempFile(int slot) { UnregisterTemp(slot); }

int RegisterTempDir(const std::string& path) { return Claim(g_dir_path, g_dir_state, path); }

void UnregisterTempDir(int slot) {
  if (slot >= 0) g_dir_state[slot].store(0);
}

void SetChildProcess(pid_t pid) { g_child.store(pid); }

void RemoveTemporaryFilesOnSignals() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction sa {};
    sa.sa_handler = RemoveTempsAndDie;
    sigemptyset(&sa.sa_mask);
    sigaction(sig, &sa, nullptr);
  }
}

OutputFolder::OutputFolder(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  created_ = !std::filesystem::exists(dir, ec);
  PrepareOutputFolder(dir);
  if (created_) slot_ = RegisterTempDir(dir);  // an interrupted command removes it if empty
}

void OutputFolder::Keep() {
  kept_ = true;
  UnregisterTempDir(slot_);
  slot_ = -1;
}

OutputFolder::~OutputFolder() {
  UnregisterTempDir(slot_);
  if (!created_ || kept_) return;
  std::error_code ec;
  if (std::filesystem::is_empty(dir_, ec)) std::filesystem::remove(dir_, ec);
}

size_t CsvTable::Column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  std::string found;
  for (const auto& h : header) found += (found.empty() ? "" : ", ") + h;
  throw std::invalid_argument(path + ": missing column '" + name + "' (columns found: " + found +
                              ")");
}

bool CsvTable::HasColumn(const std::string& name) const {
  for (const auto& h : header)
    if (h == name) return true;
  return false;
}

std::vector<double> CsvTable::Numeric(const std::string& name) const {
  const size_t c = Column(name);
  std::vector<double> v(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    const std::string& t = rows[r][c];
    double d = 0;
    const char* b = t.data();
    const char* e = b + t.size();
    if (!t.empty() && *b == '+') ++b;
    auto res = std::from_chars(b, e, d);
    if (!t.empty() && res.ec == std::errc::result_out_of_range && res.ptr == e) {
      // A number, but not one a double holds: say which end it passed.
      const bool tiny = std::abs(std::strtod(std::string(b, e).c_str(), nullptr)) < 1.0;
      throw std::invalid_argument(
          path + ":" + std::to_string(line[r]) + ": column '" + name + "': '" + Cut(t) + "' is " +
          (tiny ? "a number too small for a double (below 4.9e-324 in magnitude); expected 0 or "
                  "a value a double holds"
                : "a number too large for a double (above 1.8e308 in magnitude); expected a "
                  "finite value"));
    }
    if (t.empty() || res.ec != std::errc() || res.ptr != e) {
      throw std::invalid_argument(path + ":" + std::to_string(line[r]) + ": column '" + name +
                                  "': '" + Cut(t) +
                                  "' is not a number; expected a finite decimal value");
    }
    if (!std::isfinite(d)) {
      throw std::invalid_argument(path + ":" + std::to_string(line[r]) + ": column '" + name +
                                  "': '" + Cut(t) +
                                  "' is not finite; expected a finite decimal value");
    }
    v[r] = d;
  }
  return v;
}

std::string CsvCell(const std::string& text, char delimiter) {
  if (text.find_first_of(std::string("\"\r\n") + delimiter) == std::string::npos &&
      (text.empty() || (text.front() != ' ' && text.back() != ' ')))
    return text;
  std::string q = "\"";
  for (char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string CsvTable::Unit(const std::string& name) const {
  const size_t c = Column(name);
  return c < units.size() ? units[c] : std::string();
}

CsvTable ReadCsv(const std::string& path, size_t max_rows, char delimiter) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw std::invalid_argument(path + ": is a folder, expected a CSV file");
  RequireRegularInput(path, "a CSV file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open for reading");
  return ParseCsv(in, path, max_rows, delimiter);
}

CsvTable ParseCsv(std::istream& in, const std::string& path, size_t max_rows, char delimiter) {
  CsvTable t;
  t.path = path;
  std::string line;
  size_t no = 0;
  while (ReadBoundedLine(in, &line, kMaxCsvLineBytes, path, no + 1)) {
    ++no;
    if (no == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);  // Excel's BOM
    const std::string s = Trim(line);
    if (s.empty() || s[0] == '#') continue;
    if (t.header.empty()) {  // a file of another kind, named as what it is
      const char* kind = nullptr;
      if (s.compare(0, 4, "\x89HDF") == 0)
        kind = "an HDF5 file (name it .h5 or .hdf5 to read it as one)";
      else if (s[0] == '{' || s[0] == '[')
        kind = "JSON (a report or parameters file?)";
      else if (s.find(delimiter) == std::string::npos && s.find(": ") != std::string::npos)
        kind = "YAML or another 'key: value' text (a scenario?)";
      if (kind != nullptr)
        throw std::invalid_argument(path + ":" + std::to_string(no) + ": this is " + kind +
                                    ", not a CSV log; expected a header row such as x,y");
    }
    auto cells = SplitCsvLine(line, delimiter, path, no);
    if (t.header.empty()) {
      t.units.resize(cells.size());
      for (size_t i = 0; i < cells.size(); ++i) SplitUnit(&cells[i], &t.units[i]);
      t.header = cells;
      std::unordered_map<std::string_view, size_t> first;  // linear in the header's size
      first.reserve(cells.size());
      for (size_t i = 0; i < cells.size(); ++i) {
        if (cells[i].empty())
          throw std::invalid_argument(path + ":" + std::to_string(no) + ": header column " +
                                      std::to_string(i + 1) + " has no name");
        const auto [at, fresh] = first.emplace(t.header[i], i);
        if (!fresh)
          throw std::invalid_argument(path + ":" + std::to_string(no) + ": columns " +
                                      std::to_string(at->second + 1) + " and " +
                                      std::to_string(i + 1) + " are both named '" + Cut(cells[i]) +
                                      "'; expected unique column names");
      }
      continue;
    }
    if (cells.size() != t.header.size()) {
      throw std::invalid_argument(path + ":" + std::to_string(no) + ": " +
                                  std::to_string(cells.size()) + " cells; expected " +
                                  std::to_string(t.header.size()) + " as in the header");
    }
    if (t.rows.size() >= max_rows)
      throw std::invalid_argument(
          path + ":" + std::to_string(no) + ": more than " +
          WholeNumber(static_cast<double>(max_rows)) + " data rows; the limit is " +
          WholeNumber(static_cast<double>(max_rows)) + " (raise it with --max-samples)");
    t.rows.push_back(std::move(cells));
    t.line.push_back(no);
  }
  if (in.bad()) throw IoError(path, "read error");
  if (t.header.empty())
    throw std::invalid_argument(path + ": empty file; expected a header row and data rows");
  if (t.rows.empty()) throw std::invalid_argument(path + ": no data rows after the header");
  return t;
}

void RequireRegularInput(const std::string& path, const std::string& expected) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) return;
  throw std::invalid_argument(path +
                              ": is not a regular file (a FIFO, device or socket); "
                              "expected " +
                              expected);
}

void CheckOutputPath(const std::string& path, bool overwrite) {
  namespace fs = std::filesystem;
  if (path.empty()) throw std::invalid_argument("output path is empty");
  const fs::path p(path);
  std::error_code ec;
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  // A place that cannot be written is a runtime failure (status 1), as a full disk is; a path
  // that names a folder, or an existing output without --force, is bad input (status 2).
  if (!fs::is_directory(dir, ec))
    throw IoError(path, "cannot write: folder '" + dir.string() + "' does not exist");
  if (access(dir.c_str(), W_OK) != 0)
    throw IoError(path, "cannot write: folder '" + dir.string() + "' is not writable");
  struct stat st {};
  if (stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode))
      throw std::invalid_argument(path + ": is a folder; expected a file path to write");
    if (!S_ISREG(st.st_mode))
      throw IoError(path,
                    "exists and is not a regular file (a device, FIFO or socket); not replaced, "
                    "even with --force");
    if ((st.st_mode & 0222) == 0) throw IoError(path, "exists and is read-only; not overwritten");
    if (!overwrite)
      throw std::invalid_argument(path + ": exists; not overwritten (pass --force to replace it)");
    if (access(path.c_str(), W_OK) != 0) throw IoError(path, "exists and is not writable");
  }
}

namespace {

// The process's umask, read without changing it (Linux: /proc/self/status; else the classic
// set-and-restore, done once).
mode_t CurrentUmask() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("Umask:", 0) == 0)
      return static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8));
  static const mode_t once = [] {
    const mode_t m = umask(022);
    umask(m);
    return m;
  }();
  return once;
}

// A temporary name beside `path` that fits NAME_MAX: the file name, shortened when the suffix
// ".tmp-XXXXXX" would make it longer than 255 bytes.
std::string TempTemplate(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::string name = p.filename().string();
  const size_t suffix = std::strlen(".tmp-XXXXXX"), max_name = 255;
  if (name.size() + suffix > max_name) name = "." + name.substr(0, max_name - suffix - 1);
  return (p.has_parent_path() ? (p.parent_path() / name).string() : name) + ".tmp-XXXXXX";
}

// The finished file into place. Without overwrite, atomically only if the name is still free
// (another writer may have taken it since CheckOutputPath): renameat2(RENAME_NOREPLACE), or a
// hard link where the file system has no such rename.
void MoveIntoPlace(const std::string& tmp, const std::string& path, bool overwrite) {
  if (overwrite) {
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw IoError(path, "cannot rename the finished file into place: " + ec.message());
    return;
  }
  auto taken = [&] {
    return IoError(path,
                   "exists now (written by another process while this one wrote); not "
                   "overwritten (pass --force to replace it)");
  };
  if (renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, path.c_str(), RENAME_NOREPLACE) == 0) return;
  if (errno == EEXIST) throw taken();
  if (errno != EINVAL && errno != ENOSYS)
    throw IoError(
        path, std::string("cannot rename the finished file into place: ") + std::strerror(errno));
  if (link(tmp.c_str(), path.c_str()) != 0) {
    if (errno == EEXIST) throw taken();
    throw IoError(path,
                  std::string("cannot move the finished file into place: ") + std::strerror(errno));
  }
  std::remove(tmp.c_str());
}

}  // namespace

void WriteAtomicallyToPath(const std::string& path, bool overwrite,
                           const std::function<void(const std::string&)>& write) {
  CheckOutputPath(path, overwrite);
  std::string tmpl = TempTemplate(path);
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) throw IoError(path, "cannot create a temporary file beside it");
  // mkstemp makes 0600. An output is ordinary user data: 0666 less the umask, or, replacing a
  // file (--force), that file's own mode.
  struct stat old {};
  const mode_t mode = overwrite && stat(path.c_str(), &old) == 0 && S_ISREG(old.st_mode)
                          ? (old.st_mode & 07777)
                          : (0666 & ~CurrentUmask());
  fchmod(fd, mode);
  close(fd);
  const int slot = RegisterTemp(tmpl);  // removed on SIGINT/SIGTERM/SIGHUP
  try {
    write(tmpl);
    MoveIntoPlace(tmpl, path, overwrite);
  } catch (...) {
    std::remove(tmpl.c_str());
    UnregisterTemp(slot);
    throw;
  }
  UnregisterTemp(slot);
}

void WriteAtomically(const std::string& path, bool overwrite,
                     const std::function<void(std::ostream&)>& write) {
  WriteAtomicallyToPath(path, overwrite, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path, "cannot open the temporary file for writing");
    write(out);
    out.flush();
    if (!out) throw IoError(path, "write failed (disk full?)");
  });
}

void PrepareOutputFolder(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw IoError(dir, "cannot create the output folder");
}

}  // namespace xmr::io
