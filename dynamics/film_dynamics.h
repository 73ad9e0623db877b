#pragma once
// Time integration of the film models along an applied-field history, with CVODE:
// the LLG grain ensemble (rate effects of a fast encoder) and the Jiles-Atherton magnetization.

#include <Eigen/Core>
#include <vector>

#include "dynamics/ode_integrator.h"
#include "sensor/jiles_atherton.h"
#include "sensor/stoner_wohlfarth.h"

namespace xmr::dynamics {

// Applied field at sample times, linear in between (film frame) [s], [A/m].
struct FieldSchedule {
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> h_A_per_m;
  void Validate() const;  // throws std::invalid_argument (sizes, ascending finite times)
};

struct LlgTrajectory {
  std::vector<std::vector<Eigen::Vector3d>> m;  // [sample][grain], unit vectors
  IntegratorStats stats;
};

// m0: one start direction per grain (normalized here).
LlgTrajectory IntegrateLlg(const sensor::SwFilm& film, const FieldSchedule& schedule,
                           const std::vector<Eigen::Vector3d>& m0,
                           const IntegratorOptions& options = {});

struct JilesAthertonTrajectory {
  std::vector<Eigen::Vector3d> m_A_per_m;  // magnetization at each sample [A/m]
  IntegratorStats stats;
};

JilesAthertonTrajectory IntegrateJilesAtherton(const sensor::JilesAthertonParams& params,
                                               const FieldSchedule& schedule,
                                               const Eigen::Vector3d& m0,
                                               const IntegratorOptions& options);

}  // namespace xmr::dynamics
