// Writes a log with the installed I/O library and reads it back (HDF5 linked through the
// package): exit 0 when the values come back. Usage: io_app FILE.h5
#include <xmrsim/io/hdf5_dataset.h>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string path = argv[1];
  xmr::io::WriteLogHdf5(path, false, "log", {{"x", {0.0, 1.0, 2.0}}, {"y", {0.5, 1.5, 2.5}}},
                        {{"x", "deg"}, {"y", "deg"}}, "a consumer's log");
  const xmr::io::Hdf5Log log = xmr::io::ReadHdf5Segment(path, "log");
  const bool same = log.y.size() == 3 && log.y[2] == 2.5 && log.UnitOf("y") == "deg";
  std::printf("io consumer: %zu samples read back, unit '%s'\n", log.y.size(),
              log.UnitOf("y").c_str());
  return same ? 0 : 1;
}
