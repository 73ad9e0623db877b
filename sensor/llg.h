#pragma once
// Landau-Lifshitz-Gilbert dynamics of the grain ensemble (film frame), one unit vector m_i each:
//   dm/dt = -gamma0/(1+alpha^2) [m x H_eff + alpha m x (m x H_eff)] + c (1 - |m|^2) m
//   H_eff,i = H + H_K,i (u_i . m_i) u_i - Ms N m_i + J sum_j w_j m_j
// gamma0 = 2.211e5 m/(A s); N = diag(Nx, Ny, Nz) the strip's demagnetizing factors; u_i the
// in-plane easy axis. The last term (c = gamma0 Ms / (1+alpha^2)) pulls |m| back to 1 without
// changing the dynamics on the sphere. Physics only: right-hand side and Jacobian, no integrator.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "xmrsim/sensor/stoner_wohlfarth.h"

namespace xmr::sensor {

class LlgFilm {
 public:
  explicit LlgFilm(const SwFilm& film);
  int size() const { return 3 * k_; }  // state: m_0, m_1, ... (x, y, z each)
  // Effective field of grain i [A/m].
  Eigen::Vector3d EffectiveField(int i, const Eigen::Vector3d& h, const double* m) const;
  // dm/dt [1/s] for the applied field h [A/m] (film frame).
  void Rhs(const Eigen::Vector3d& h, const double* m, double* dmdt) const;
  // J = d(dm/dt)/dm, written as set(row, col, value) for each structurally non-zero entry
  // (3x3 blocks on the diagonal; all blocks when the grains are coupled).
  template <typename Set>
  void Jacobian(const Eigen::Vector3d& h, const double* m, Set&& set) const;
  bool coupled() const { return j_ != 0.0; }
  double damping() const { return alpha_; }

 private:
  Eigen::Matrix3d BlockDiag(int i, const Eigen::Vector3d& mi, const Eigen::Vector3d& hi) const;
  Eigen::Matrix3d BlockOff(const Eigen::Vector3d& mi, double wj) const;
  int k_;
  std::vector<Eigen::Vector3d> u_;
  std::vector<double> hk_, w_;
  Eigen::Vector3d n_ms_;  // Ms (Nx, Ny, Nz) [A/m]
  double j_, alpha_, g_, c_;
};

template <typename Set>
void LlgFilm::Jacobian(const Eigen::Vector3d& h, const double* m, Set&& set) const {
  for (int i = 0; i < k_; ++i) {
    const Eigen::Vector3d mi(m[3 * i], m[3 * i + 1], m[3 * i + 2]);
    const Eigen::Matrix3d d = BlockDiag(i, mi, EffectiveField(i, h, m));
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) set(3 * i + a, 3 * i + b, d(a, b));
    if (!coupled()) continue;
    for (int jg = 0; jg < k_; ++jg) {
      const Eigen::Matrix3d o = BlockOff(mi, w_[jg]);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          if (jg != i) set(3 * i + a, 3 * jg + b, o(a, b));
    }
  }
}

}  // namespace xmr::sensor
