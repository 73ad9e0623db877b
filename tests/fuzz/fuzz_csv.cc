// libFuzzer target: the CSV log reader (io::ParseCsv) and its number parser. Any input must end
// in a table or a std::invalid_argument; nothing else (no crash, no other exception, no hang).
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "xmrsim/io/files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const xmr::io::CsvTable t = xmr::io::ParseCsv(in, "fuzz.csv", 100000);
    for (const auto& h : t.header) {
      try {
        (void)t.Numeric(h);
      } catch (const std::invalid_argument&) {
      }
    }
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
