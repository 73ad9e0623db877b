#pragma once
// File I/O shared by the commands: CSV logs, atomic writes that never leave a half-written file,
// and output-path checks that refuse to overwrite a user's data silently.

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "common/format.h"

namespace xmr::io {

// A CSV file with a header row; cells kept as text so that unknown columns pass through intact.
struct CsvTable {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<size_t> line;  // 1-based file line of each row

  // Index of a column; throws std::invalid_argument naming the file and the columns present.
  size_t Column(const std::string& name) const;
  bool HasColumn(const std::string& name) const;
  // A column as finite numbers; throws naming file, line, column and the offending text.
  std::vector<double> Numeric(const std::string& name) const;
};

// Reads a comma-separated file with a header row. Blank lines and lines starting with '#' are
// skipped. Throws std::invalid_argument (unreadable, empty, ragged row) naming file and line.
CsvTable ReadCsv(const std::string& path);

// Throws std::invalid_argument unless `path` can be written: its folder exists and is writable,
// it is not a folder, it does not exist yet unless overwrite is set, and it is not read-only.
void CheckOutputPath(const std::string& path, bool overwrite);

// Writes through a temporary file in the same folder, then renames it over `path`; on any
// failure the temporary file is removed and the exception propagates. Calls CheckOutputPath.
void WriteAtomically(const std::string& path, bool overwrite,
                     const std::function<void(std::ostream&)>& write);

// Creates an output folder (and its parents) if needed; throws std::invalid_argument naming it
// when it cannot be created or is not a folder.
void PrepareOutputFolder(const std::string& dir);

// The same for writers that need a file name (HDF5): `write` receives the temporary path.
void WriteAtomicallyToPath(const std::string& path, bool overwrite,
                           const std::function<void(const std::string& tmp_path)>& write);

}  // namespace xmr::io
