#pragma once
// Finite 3D scale: a chain of uniformly z-magnetized cuboids (poles) of width W across the scale,
// so that the scale's width, its ends, a lateral offset and the yaw of the read head matter.
//
// A z-magnetized cuboid is two charged rectangles (sigma = +-M on its top and bottom faces). The
// field of a rectangle [x1,x2] x [y1,y2] at z0 with charge sigma, at (X, Y, Z), is
//   H = sigma/(4 pi) sum_corners (+-) (-ln(v + R), -ln(u + R), atan(u v / (w R)))
// with u = X - x', v = Y - y', w = Z - z0, R = |(u, v, w)| (the closed form magpylib uses for
// cuboids, Yang 1990 / Camacho & Sosa 2013). Soft-iron backing as in the 2D model (images).

#include <vector>

#include "xmrsim/scale/multipole_scale.h"

namespace xmr::scale {

class CuboidScale final : public FieldSource {
 public:
  // width_m: scale width W [m], centred on y = 0.
  CuboidScale(const MultipoleScaleOptions& options, PoleLayout layout, double width_m,
              int transition_substrips = 8);
  void Field(const Eigen::Ref<const Points>& r, Eigen::Ref<Points> h) const override;
  double width_m() const { return width_m_; }

 private:
  std::vector<ChargeStrip> strips_;
  double width_m_;
};

// Field of one charged rectangle (sigma [A/m]) at a point [m]; H [A/m]. Exposed for tests.
Eigen::Vector3d RectangleField(double x1, double x2, double y1, double y2, double z0, double sigma,
                               const Eigen::Vector3d& r);

}  // namespace xmr::scale
