// libFuzzer target: the HDF5 log reader (io::ReadHdf5SegmentInThisProcess under libFuzzer; the
// replay test uses io::ReadHdf5Segment, which parses in a child process, as every command does).
// Each input is written to a file in /dev/shm (memory; /tmp without it) and read as a user's file
// would be: the same driver, the same checks. Any input must end in a log whose datasets all have
// x's length, or in std::invalid_argument / xmr::IoError.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "xmrsim/common/errors.h"
#include "xmrsim/io/hdf5_dataset.h"

namespace {

const std::string& ScratchFile() {
  static const std::string path =
      (std::filesystem::is_directory("/dev/shm") ? std::string("/dev/shm") : std::string("/tmp")) +
      "/xmr_fuzz_hdf5_" + std::to_string(::getpid()) + ".h5";
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = ScratchFile();
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  // One segment per input (chosen by the size, so both are reached): a file open costs most.
  const char* segment = size % 2 ? "calibration" : "validation";
  try {
#ifdef XMR_FUZZ_IN_PROCESS  // libFuzzer: the reader's own code, where the sanitizers see it
    const auto log = xmr::io::ReadHdf5SegmentInThisProcess(path, segment);
#else  // the corpus replay: the reader the commands use (a library crash is an error)
    const auto log = xmr::io::ReadHdf5Segment(path, segment);
#endif
    const size_t n = log.x.size();
    if (log.y.size() != n || (!log.time.empty() && log.time.size() != n) ||
        (!log.position.empty() && log.position.size() != n) ||
        (!log.y_comp.empty() && log.y_comp.size() != n))
      std::abort();  // a log whose columns differ in length was handed out
  } catch (const std::invalid_argument&) {
  } catch (const xmr::IoError&) {
  }
  std::remove(path.c_str());
  return 0;
}
