// libFuzzer target: the HDF5 log reader (io::ReadHdf5SegmentFromImage, the code behind every
// command that reads a .h5 log) on file images in memory. Any input must end in a log whose
// datasets all have x's length, or in std::invalid_argument / xmr::IoError.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#include "common/errors.h"
#include "io/hdf5_dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  for (const char* segment : {"calibration", "validation"}) {
    try {
      const auto log = xmr::io::ReadHdf5SegmentFromImage(data, size, "fuzz.h5", segment);
      const size_t n = log.x.size();
      if (log.y.size() != n || (!log.time.empty() && log.time.size() != n) ||
          (!log.position.empty() && log.position.size() != n) ||
          (!log.y_comp.empty() && log.y_comp.size() != n))
        std::abort();  // a log whose columns differ in length was handed out
    } catch (const std::invalid_argument&) {
    } catch (const xmr::IoError&) {
    }
  }
  return 0;
}
