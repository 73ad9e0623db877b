#include "io/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/errors.h"

namespace xmr::io {
namespace {

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      cells.push_back(Trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  cells.push_back(Trim(cur));
  return cells;
}

}  // namespace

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
    if (t.empty() || res.ec != std::errc() || res.ptr != e) {
      throw std::invalid_argument(path + ":" + std::to_string(line[r]) + ": column '" + name +
                                  "': '" + t +
                                  "' is not a number; expected a finite decimal value");
    }
    if (!std::isfinite(d)) {
      throw std::invalid_argument(path + ":" + std::to_string(line[r]) + ": column '" + name +
                                  "': '" + t + "' is not finite; expected a finite decimal value");
    }
    v[r] = d;
  }
  return v;
}

CsvTable ReadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path, "cannot open for reading");
  if (std::filesystem::is_directory(path))
    throw std::invalid_argument(path + ": is a folder, expected a CSV file");
  CsvTable t;
  t.path = path;
  std::string line;
  size_t no = 0;
  while (std::getline(in, line)) {
    ++no;
    const std::string s = Trim(line);
    if (s.empty() || s[0] == '#') continue;
    auto cells = SplitCsvLine(line);
    if (t.header.empty()) {
      t.header = cells;
      for (size_t i = 0; i < cells.size(); ++i) {
        if (cells[i].empty())
          throw std::invalid_argument(path + ":" + std::to_string(no) + ": header column " +
                                      std::to_string(i + 1) + " has no name");
      }
      continue;
    }
    if (cells.size() != t.header.size()) {
      throw std::invalid_argument(path + ":" + std::to_string(no) + ": " +
                                  std::to_string(cells.size()) + " cells; expected " +
                                  std::to_string(t.header.size()) + " as in the header");
    }
    t.rows.push_back(std::move(cells));
    t.line.push_back(no);
  }
  if (in.bad()) throw IoError(path, "read error");
  if (t.header.empty())
    throw std::invalid_argument(path + ": empty file; expected a header row and data rows");
  if (t.rows.empty()) throw std::invalid_argument(path + ": no data rows after the header");
  return t;
}

void CheckOutputPath(const std::string& path, bool overwrite) {
  namespace fs = std::filesystem;
  if (path.empty()) throw std::invalid_argument("output path is empty");
  const fs::path p(path);
  std::error_code ec;
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    throw std::invalid_argument(path + ": cannot write: folder '" + dir.string() +
                                "' does not exist");
  if (access(dir.c_str(), W_OK) != 0)
    throw std::invalid_argument(path + ": cannot write: folder '" + dir.string() +
                                "' is not writable");
  struct stat st {};
  if (stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode))
      throw std::invalid_argument(path + ": is a folder; expected a file path to write");
    if ((st.st_mode & 0222) == 0)
      throw std::invalid_argument(path + ": exists and is read-only; not overwritten");
    if (!overwrite)
      throw std::invalid_argument(path + ": exists; not overwritten (pass --force to replace it)");
    if (access(path.c_str(), W_OK) != 0)
      throw std::invalid_argument(path + ": exists and is not writable");
  }
}

void WriteAtomicallyToPath(const std::string& path, bool overwrite,
                           const std::function<void(const std::string&)>& write) {
  CheckOutputPath(path, overwrite);
  std::string tmpl = path + ".tmp-XXXXXX";
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) throw IoError(path, "cannot create a temporary file beside it");
  fchmod(fd, 0644);  // mkstemp makes 0600; an output file is ordinary user data
  close(fd);
  try {
    write(tmpl);
    std::error_code ec;
    std::filesystem::rename(tmpl, path, ec);
    if (ec) throw IoError(path, "cannot rename the finished file into place: " + ec.message());
  } catch (...) {
    std::remove(tmpl.c_str());
    throw;
  }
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
