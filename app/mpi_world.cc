#include "xmrsim/app/mpi_world.h"

#include <cstdlib>
#include <stdexcept>

#ifdef XMR_HAVE_MPI
// The C API only: Open MPI's deprecated C++ bindings would need libmpi_cxx.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace xmr::app {

bool LaunchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

#ifdef XMR_HAVE_MPI

namespace {
void Check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}
}  // namespace

bool MpiWorld::Built() { return true; }

std::string MpiWorld::LibraryVersion() {
  char v[MPI_MAX_LIBRARY_VERSION_STRING];
  int n = 0;
  MPI_Get_library_version(v, &n);  // callable before MPI_Init
  std::string s(v, static_cast<size_t>(n));
  const auto nl = s.find_first_of(",\n");
  return nl == std::string::npos ? s : s.substr(0, nl);
}

MpiWorld::MpiWorld() {
  if (!LaunchedByMpi()) return;
  int provided = 0;
  // Only the main thread calls MPI; the points run on worker threads in between.
  Check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  active_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiWorld::~MpiWorld() {
  if (active_) MPI_Finalize();
}

int MpiWorld::Broadcast(int value) const {
  if (active_) Check(MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return value;
}

void MpiWorld::Barrier() const {
  if (active_) Check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier");
}

std::vector<std::string> MpiWorld::Gather(const std::string& bytes) const {
  if (!active_) return {bytes};
  if (bytes.size() > static_cast<size_t>(INT32_MAX))
    throw std::runtime_error("MPI: a rank's results exceed 2 GiB");
  int n = static_cast<int>(bytes.size());
  std::vector<int> sizes(rank_ == 0 ? static_cast<size_t>(size_) : 0), offsets(sizes.size());
  Check(MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Gather");
  std::string all;
  if (rank_ == 0) {
    long long total = 0;
    for (size_t r = 0; r < sizes.size(); ++r) {
      offsets[r] = static_cast<int>(total);
      total += sizes[r];
    }
    if (total > INT32_MAX) throw std::runtime_error("MPI: the gathered results exceed 2 GiB");
    all.resize(static_cast<size_t>(total));
  }
  Check(MPI_Gatherv(bytes.data(), n, MPI_CHAR, all.data(), sizes.data(), offsets.data(), MPI_CHAR,
                    0, MPI_COMM_WORLD),
        "MPI_Gatherv");
  std::vector<std::string> out;
  for (size_t r = 0; r < sizes.size(); ++r)
    out.push_back(all.substr(static_cast<size_t>(offsets[r]), static_cast<size_t>(sizes[r])));
  return out;
}

#else  // a build without MPI: always a world of one

bool MpiWorld::Built() { return false; }
std::string MpiWorld::LibraryVersion() { return "none"; }
MpiWorld::MpiWorld() {
  if (LaunchedByMpi())
    throw std::runtime_error(
        "started by an MPI launcher, but this xmrsim was built without MPI (cmake "
        "-DXMR_MPI=ON with libopenmpi-dev installed); expected a plain `xmrsim sweep`");
}
MpiWorld::~MpiWorld() = default;
int MpiWorld::Broadcast(int value) const { return value; }
void MpiWorld::Barrier() const {}
std::vector<std::string> MpiWorld::Gather(const std::string& bytes) const { return {bytes}; }

#endif

MpiWorld& MpiWorld::Get() {
  static MpiWorld world;
  return world;
}

}  // namespace xmr::app
