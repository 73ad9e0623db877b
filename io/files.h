#pragma once
// File I/O shared by the commands: CSV logs, atomic writes that never leave a half-written file,
// and output-path checks that refuse to overwrite a user's data silently.

#include <sys/types.h>

#include <functional>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "xmrsim/common/format.h"

namespace xmr::io {

// A CSV file with a header row; cells kept as text so that unknown columns pass through intact.
struct CsvTable {
  std::string path;
  std::vector<std::string> header;  // column names, a "[unit]" suffix split off into units
  std::vector<std::string> units;   // per column; "" when the header gives none
  std::vector<std::vector<std::string>> rows;
  std::vector<size_t> line;  // 1-based file line of each row

  // Index of a column; throws std::invalid_argument naming the file and the columns present.
  size_t Column(const std::string& name) const;
  bool HasColumn(const std::string& name) const;
  // The unit a header gave a column ("x [deg]" -> "deg"), "" when none.
  std::string Unit(const std::string& name) const;
  // A column as finite numbers; throws naming file, line, column and the offending text.
  std::vector<double> Numeric(const std::string& name) const;
};

// Limits of a CSV log (README, "Limits"): rows (a command's --max-samples raises it) and the
// length of one line.
inline constexpr size_t kMaxCsvRows = 10'000'000;
inline constexpr size_t kMaxCsvLineBytes = 1 << 20;

// Reads a comma-separated file with a header row. Blank lines and lines starting with '#' are
// skipped; a UTF-8 byte-order mark (Excel) is dropped; cells may be quoted (RFC 4180, within
// one line); a header cell "name [unit]" names column `name` with that unit. Throws
// std::invalid_argument (unreadable, empty, ragged row, duplicate column names, over the
// limits) naming file and line.
CsvTable ReadCsv(const std::string& path, size_t max_rows = kMaxCsvRows, char delimiter = ',');
// The same from a stream; `name` stands for the file in messages.
CsvTable ParseCsv(std::istream& in, const std::string& name, size_t max_rows = kMaxCsvRows,
                  char delimiter = ',');
// A cell for a CSV output: quoted (RFC 4180) when it holds the delimiter, a quote or a line
// break, or starts or ends with a space.
std::string CsvCell(const std::string& text, char delimiter = ',');

// A value echoed in a message, cut to about 80 characters.
std::string Echo(const std::string& text);

// Throws std::invalid_argument unless `path` can be written: its folder exists and is writable,
// it is not a folder nor any other non-regular file (device, FIFO), it does not exist yet unless
// overwrite is set, and it is not read-only.
void CheckOutputPath(const std::string& path, bool overwrite);

// An input must be a regular file (or a folder, which each reader refuses in its own words): a
// FIFO would block the read forever, a device or socket has no end. std::invalid_argument
// naming the path and what was expected; a path that does not exist passes (its open fails).
void RequireRegularInput(const std::string& path, const std::string& expected);

// Writes through a temporary file in the same folder, then renames it over `path`; on any
// failure the temporary file is removed and the exception propagates. Calls CheckOutputPath.
void WriteAtomically(const std::string& path, bool overwrite,
                     const std::function<void(std::ostream&)>& write);

// Creates an output folder (and its parents) if needed; throws std::invalid_argument naming it
// when it cannot be created or is not a folder.
void PrepareOutputFolder(const std::string& dir);

// An output folder made for one command: created if needed, and removed again at the end of
// scope unless Keep() was called, when this command created it and it is still empty (a failed
// run leaves nothing behind).
class OutputFolder {
 public:
  explicit OutputFolder(const std::string& dir);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  void Keep();

 private:
  std::string dir_;
  bool created_ = false, kept_ = false;
  int slot_ = -1;
};

// For the signal handler (RemoveTemporaryFilesOnSignals): a temporary file or an empty folder to
// remove, and the child process to end, if a signal ends the command. Slots are returned for
// unregistering (-1: none free; that one is then not cleaned up).
int RegisterTempFile(const std::string& path);
void UnregisterTempFile(int slot);
int RegisterTempDir(const std::string& path);
void UnregisterTempDir(int slot);
void SetChildProcess(pid_t pid);  // 0: none

// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove the temporary files of writes
// in progress (WriteAtomically*), then end the process as the signal would. Call once (main).
void RemoveTemporaryFilesOnSignals();

// The same for writers that need a file name (HDF5): `write` receives the temporary path.
void WriteAtomicallyToPath(const std::string& path, bool overwrite,
                           const std::function<void(const std::string& tmp_path)>& write);

}  // namespace xmr::io
