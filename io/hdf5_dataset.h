#pragma once
// Self-describing HDF5 datasets of a simulation: a group per segment (/calibration,
// /validation) with time, position, x, y, y_comp (compensated runs only), field (n x 3),
// magnetization_angle (n x films, a `films` attribute describes each), amplitude_ratio,
// film_saturation and signals (n x 2), each with `units` and `description` attributes
// (variable-length UTF-8 strings) and `time` attached as their dimension scale; root attributes
// `scenario` (the resolved YAML), `seed` (uint64) and `version`. Datasets are chunked,
// extendible, shuffled and deflated, so a simulation streams into the file as it runs. Written
// atomically and without object timestamps, so that the same scenario and seed give a bit-identical
// file.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "xmrsim/sim/pipeline.h"

namespace xmr::io {

// Rows per HDF5 chunk, and the deflate level (after the shuffle filter) of every dataset.
constexpr size_t kHdf5ChunkRows = 4096;
constexpr int kHdf5Deflate = 4;

// Writes a dataset as samples arrive (a SampleSink for Simulate), into `file` (a temporary
// path; WriteAtomicallyToPath renames it). `display_path` names the file in errors. The room
// the scenario's samples need is checked on the file system (and against a file-size limit)
// before the file is created and before every chunk: a full disk is an IoError, not a failed
// HDF5 write.
class Hdf5DatasetWriter final : public sim::SampleSink {
 public:
  // films: sim::FilmDescriptions of the scenario (one column of magnetization_angle each);
  // expected_samples: the samples to come (< 0: sim::EstimateSamples, an upper bound).
  Hdf5DatasetWriter(const std::string& file, const std::string& display_path,
                    const sim::Scenario& scenario, const std::vector<std::string>& films,
                    bool with_y_comp, double expected_samples = -1);
  ~Hdf5DatasetWriter() override;
  void Append(sim::Segment segment, const sim::EncoderSample* samples, size_t n) override;
  // A whole segment from memory, y_comp included when the writer has it.
  void AppendSegment(sim::Segment segment, const sim::SegmentData& data);
  void Close();  // flushes and closes; throws IoError on failure

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A log as HDF5 (what `compensate` writes for an output ending in .h5): group /<segment> with
// one chunked, deflated dataset per column, `units` from `units` (name, unit) and `description`
// attributes, and `time` as the dimension scale of the others when it is a column. Atomic.
void WriteLogHdf5(const std::string& path, bool overwrite, const std::string& segment,
                  const std::vector<std::pair<std::string, std::vector<double>>>& columns,
                  const std::vector<std::pair<std::string, std::string>>& units,
                  const std::string& description);

// `compensate` from an HDF5 log to an HDF5 output: a copy of the input file (every group,
// dataset, unit, description, dimension scale and root attribute: scenario, seed, version) with
// /<segment>/y_comp and /<segment>/e_hat written in `unit` (replacing the input's, which the
// caller allows only when asked) and a root attribute `compensated` describing how. Atomic.
void WriteCompensatedCopyHdf5(const std::string& path, bool overwrite, const std::string& input,
                              const std::string& segment, const std::vector<double>& y_comp,
                              const std::vector<double>& e_hat, const std::string& unit,
                              const std::string& description);

// True once an HDF5 write failed in this process. HDF5 cannot clean up a file whose write
// failed (its clean-up at exit may crash), so the program ends with _Exit after reporting.
bool Hdf5WriteFailed();

// A simulation from memory (y_comp included when it was compensated).
void WriteSimulationHdf5(const std::string& path, const sim::Simulation& sim, bool overwrite);
// Simulates the scenario straight into the file (no y_comp), chunk by chunk.
void SimulateToHdf5(const std::string& path, const sim::Scenario& scenario, bool overwrite,
                    const sim::SimulateOptions& options);

// The largest dataset a log may declare (samples per dataset; 800 MB of doubles).
constexpr unsigned long long kMaxHdf5LogSamples = 100000000ull;
// The largest chunk a log's dataset may declare [bytes].
constexpr double kMaxHdf5ChunkBytes = 64.0 * (1 << 20);

// Reads one segment's reference x and output y (and y_comp when present) [deg].
struct Hdf5Log {
  std::vector<double> x, y, y_comp, time, position;
  std::vector<double> field_channel, distance;  // [T], [m]; empty in files without them
  // The `units` attribute of each dataset read that has a short text one: (name, unit).
  std::vector<std::pair<std::string, std::string>> units;
  std::string UnitOf(const std::string& name) const;  // "" when the file gives none
};
// The file is parsed in a child process (fork): a crash, hang (over kHdf5ReadTimeoutSeconds) or
// runaway allocation (beyond kHdf5ReaderMemoryBytes) of the HDF5 library on a malformed file is
// an IoError naming the file.
// Throws std::invalid_argument for a file that is HDF5 but not a log (missing or mis-shaped
// datasets, over the limits).
Hdf5Log ReadHdf5Segment(const std::string& path, const std::string& segment);
// The same in the calling process, without that protection (the fuzz target, which must see
// the reader's own faults).
Hdf5Log ReadHdf5SegmentInThisProcess(const std::string& path, const std::string& segment);
constexpr int kHdf5ReadTimeoutSeconds = 120;
constexpr double kHdf5ReaderMemoryBytes = 8.0 * (1ull << 30);  // beyond what the child has

bool IsHdf5Path(const std::string& path);

}  // namespace xmr::io
