#pragma once
// The field a magnetic scale makes: H [A/m] at points r = (x, y, z) [m], x along the scale,
// y across it, z height above its surface (the scale's top face is z = 0).

#include <Eigen/Core>
#include <string>

#include "xmrsim/common/constants.h"

namespace xmr::scale {

// Columns are points (3 x n) [m] or fields (3 x n) [A/m].
using Points = Eigen::Matrix3Xd;

class FieldSource {
 public:
  virtual ~FieldSource() = default;
  // h.col(k) = H(r.col(k)) [A/m]; h must be 3 x r.cols().
  virtual void Field(const Eigen::Ref<const Points>& r, Eigen::Ref<Points> h) const = 0;
  Eigen::Vector3d FieldAt(const Eigen::Vector3d& r) const;
};

}  // namespace xmr::scale
