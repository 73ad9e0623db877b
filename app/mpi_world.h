#pragma once
// The MPI world of a sweep. A process started by an MPI launcher (mpirun, mpiexec, Slurm's srun)
// in a build with MPI joins the launcher's world on first use; any other process is a world of
// one (rank 0 of size 1), with no MPI call made, so that a plain `xmrsim sweep` never needs an
// MPI runtime. Only app/ sees MPI (docs/sweeps.md).
#include <string>
#include <vector>

namespace xmr::app {

class MpiWorld {
 public:
  // The process's world (initialized once; finalized at exit).
  static MpiWorld& Get();
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool active() const { return active_; }
  // Whether this build can join an MPI world, and the library it was built against.
  static bool Built();
  static std::string LibraryVersion();

  // Rank 0's value, on every rank.
  int Broadcast(int value) const;
  // Each rank's bytes to rank 0, in rank order (the other ranks get an empty vector).
  std::vector<std::string> Gather(const std::string& bytes) const;
  void Barrier() const;

  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;
  ~MpiWorld();

 private:
  MpiWorld();
  int rank_ = 0, size_ = 1;
  bool active_ = false;
};

// True when the environment shows an MPI launcher (Open MPI, MPICH/Hydra, PMIx, Slurm with
// PMI), i.e. when MpiWorld::Get() would join a world.
bool LaunchedByMpi();

}  // namespace xmr::app
