#include "xmrsim/sensor/llg.h"

#include <cmath>

#include "xmrsim/common/constants.h"

namespace xmr::sensor {
namespace {

Eigen::Matrix3d Cross(const Eigen::Vector3d& v) {  // [v]x w = v x w
  Eigen::Matrix3d c;
  c << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return c;
}

}  // namespace

LlgFilm::LlgFilm(const SwFilm& film) : k_(film.size()) {
  const auto& o = film.options();
  for (const auto& g : film.grains()) {
    u_.emplace_back(std::cos(g.easy_axis_rad), std::sin(g.easy_axis_rad), 0.0);
    hk_.push_back(g.hk_A_per_m);
    w_.push_back(g.weight);
  }
  n_ms_ = o.ms_A_per_m * film.demag_factors();
  j_ = o.coupling_A_per_m;
  alpha_ = o.damping;
  g_ = kGamma0 / (1.0 + alpha_ * alpha_);
  c_ = g_ * o.ms_A_per_m;
}

Eigen::Vector3d LlgFilm::EffectiveField(int i, const Eigen::Vector3d& h, const double* m) const {
  const Eigen::Vector3d mi(m[3 * i], m[3 * i + 1], m[3 * i + 2]);
  Eigen::Vector3d he = h + hk_[i] * u_[i].dot(mi) * u_[i] - n_ms_.cwiseProduct(mi);
  if (j_ != 0.0) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int k = 0; k < k_; ++k)
      mean += w_[k] * Eigen::Vector3d(m[3 * k], m[3 * k + 1], m[3 * k + 2]);
    he += j_ * mean;
  }
  return he;
}

void LlgFilm::Rhs(const Eigen::Vector3d& h, const double* m, double* dmdt) const {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  if (j_ != 0.0)
    for (int k = 0; k < k_; ++k)
      mean += w_[k] * Eigen::Vector3d(m[3 * k], m[3 * k + 1], m[3 * k + 2]);
  for (int i = 0; i < k_; ++i) {
    const Eigen::Vector3d mi(m[3 * i], m[3 * i + 1], m[3 * i + 2]);
    const Eigen::Vector3d he =
        h + hk_[i] * u_[i].dot(mi) * u_[i] - n_ms_.cwiseProduct(mi) + j_ * mean;
    const Eigen::Vector3d mxh = mi.cross(he);
    const Eigen::Vector3d f =
        -g_ * (mxh + alpha_ * mi.cross(mxh)) + c_ * (1.0 - mi.squaredNorm()) * mi;
    dmdt[3 * i] = f.x();
    dmdt[3 * i + 1] = f.y();
    dmdt[3 * i + 2] = f.z();
  }
}

// d f_i / d m_i with H_eff = H0 + A m_i (A = H_K u u^T - Ms N, plus J w_i I from the coupling):
//   d(m x H)/dm = [m]x A - [H]x
//   d(m x (m x H))/dm = (m.H) I + m (H^T + m^T A) - |m|^2 A - 2 H m^T
//   d(c (1 - |m|^2) m)/dm = c (1 - |m|^2) I - 2 c m m^T
Eigen::Matrix3d LlgFilm::BlockDiag(int i, const Eigen::Vector3d& mi,
                                   const Eigen::Vector3d& he) const {
  Eigen::Matrix3d a = hk_[i] * u_[i] * u_[i].transpose();
  a.diagonal() -= n_ms_;
  a.diagonal().array() += j_ * w_[i];
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d d1 = Cross(mi) * a - Cross(he);
  const Eigen::Matrix3d d2 = mi.dot(he) * I + mi * (he.transpose() + mi.transpose() * a) -
                             mi.squaredNorm() * a - 2.0 * he * mi.transpose();
  return -g_ * (d1 + alpha_ * d2) + c_ * ((1.0 - mi.squaredNorm()) * I - 2.0 * mi * mi.transpose());
}

// d f_i / d m_j (j != i) through the coupling: A = J w_j I, no direct dependence.
Eigen::Matrix3d LlgFilm::BlockOff(const Eigen::Vector3d& mi, double wj) const {
  const double s = j_ * wj;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d d1 = s * Cross(mi);
  const Eigen::Matrix3d d2 = s * (mi * mi.transpose() - mi.squaredNorm() * I);
  return -g_ * (d1 + alpha_ * d2);
}

}  // namespace xmr::sensor
