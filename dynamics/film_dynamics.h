#pragma once
// Time integration of the film models along an applied-field history, with CVODE:
// the LLG grain ensemble (rate effects of a fast encoder) and the Jiles-Atherton magnetization.

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "xmrsim/dynamics/ode_integrator.h"
#include "xmrsim/sensor/jiles_atherton.h"
#include "xmrsim/sensor/stoner_wohlfarth.h"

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

// The LLG grain ensemble advanced sample by sample (the streaming encoder's dynamic film): the
// field is linear in time between the samples given, and the integrator stops at each one.
//
// The adiabatic shortcut (uncoupled grains; off unless set): a grain that ended the last sample
// at rest (its torque angle |m x H_eff| / |H_eff| below settled_rad) and whose relaxation time
// tau = (1 + alpha^2) / (alpha gamma0 |H_eff|) is below max_relaxation_ratio of the sample's
// duration follows its energy minimum to the new field without integration, as long as that
// minimum persists (no switching: sensor::FollowMinimum does not jump). Its precession has then
// decayed by exp(-dt / tau) < exp(-1 / max_relaxation_ratio) within the sample, and what the
// shortcut leaves out is the adiabatic lag behind the moving minimum, about tau / dt of the
// sample's turn. A grain whose minimum vanishes (a switching event), or that is not at rest, is
// integrated by CVODE as before, from the shortcut's state.
struct AdiabaticOptions {
  double max_relaxation_ratio = 0.0;  // 0 = off; e.g. 1e-3
  double settled_rad = 1e-6;
};

class LlgStepper {
 public:
  LlgStepper(const sensor::SwFilm& film, const IntegratorOptions& options,
             const AdiabaticOptions& adiabatic = {});
  ~LlgStepper();
  LlgStepper(LlgStepper&&) noexcept;
  // m0: one start direction per grain (normalized here), at time t0 in field h0 [A/m].
  void Reset(double t0_s, const Eigen::Vector3d& h0, const std::vector<Eigen::Vector3d>& m0);
  // Integrates to t1 > time() with the field going linearly to h1; throws on failure.
  void Advance(double t1_s, const Eigen::Vector3d& h1);
  double time() const { return t_; }
  std::vector<Eigen::Vector3d> m() const;  // unit vectors [grain]
  IntegratorStats stats() const;
  // Grain-samples advanced by the adiabatic shortcut, and by CVODE.
  long adiabatic_steps() const;
  long integrated_steps() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double t_ = 0;
  Eigen::Vector3d h_ = Eigen::Vector3d::Zero();
};

// m0: one start direction per grain (normalized here).
LlgTrajectory IntegrateLlg(const sensor::SwFilm& film, const FieldSchedule& schedule,
                           const std::vector<Eigen::Vector3d>& m0,
                           const IntegratorOptions& options = {});

struct JilesAthertonTrajectory {
  std::vector<Eigen::Vector3d> m_A_per_m;  // magnetization at each sample [A/m]
  IntegratorStats stats;
};

// Jiles-Atherton advanced sample by sample (the streaming form of IntegrateJilesAtherton).
class JilesAthertonStepper {
 public:
  JilesAthertonStepper(const sensor::JilesAthertonParams& params, const IntegratorOptions& options);
  ~JilesAthertonStepper();
  JilesAthertonStepper(JilesAthertonStepper&&) noexcept;
  void Reset(double t0_s, const Eigen::Vector3d& h0, const Eigen::Vector3d& m0_A_per_m);
  // Integrates to t1 > time() with the field going linearly to h1; a reversal of the field's
  // direction of change restarts the multistep history (a kink of the right-hand side).
  void Advance(double t1_s, const Eigen::Vector3d& h1);
  double time() const { return t_; }
  Eigen::Vector3d m_A_per_m() const;
  IntegratorStats stats() const;
  // Grain-samples advanced by the adiabatic shortcut, and by CVODE.
  long adiabatic_steps() const;
  long integrated_steps() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double t_ = 0;
  Eigen::Vector3d h_ = Eigen::Vector3d::Zero(), last_rate_ = Eigen::Vector3d::Zero();
  bool moved_ = false;
};

JilesAthertonTrajectory IntegrateJilesAtherton(const sensor::JilesAthertonParams& params,
                                               const FieldSchedule& schedule,
                                               const Eigen::Vector3d& m0,
                                               const IntegratorOptions& options);

}  // namespace xmr::dynamics
