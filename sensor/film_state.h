#pragma once
// What the bridges read from a film: each grain's magnetization direction (film frame) and its
// share of the element's volume.

#include <Eigen/Core>
#include <vector>

#include "xmrsim/sensor/stoner_wohlfarth.h"

namespace xmr::sensor {

struct FilmState {
  std::vector<Eigen::Vector3d> m;  // unit vectors, film frame
  std::vector<double> weight;      // sums to 1
  // Weighted mean magnetization (|mean| <= 1).
  Eigen::Vector3d Mean() const {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < m.size(); ++i) s += weight[i] * m[i];
    return s;
  }
};

// The moments the bridges read (stoner_wohlfarth.h), summed in grain order.
inline FilmMoments MomentsOf(const FilmState& f) {
  FilmMoments m;
  for (size_t i = 0; i < f.m.size(); ++i) {
    const double w = f.weight[i], x = f.m[i].x(), y = f.m[i].y();
    m.mx += w * x;
    m.my += w * y;
    m.mz += w * f.m[i].z();
    m.mxx += w * (x * x);
    m.mxy += w * (x * y);
    m.myy += w * (y * y);
  }
  return m;
}

inline FilmState StateOf(const QuasiStaticSolver& qs) {
  FilmState s;
  for (int i = 0; i < qs.film().size(); ++i) {
    s.m.emplace_back(qs.states().c[i], qs.states().s[i], 0.0);
    s.weight.push_back(qs.film().grains()[i].weight);
  }
  return s;
}

inline FilmState StateOf(const SwFilm& film, const std::vector<Eigen::Vector3d>& m) {
  FilmState s{m, {}};
  for (const auto& g : film.grains()) s.weight.push_back(g.weight);
  return s;
}

}  // namespace xmr::sensor
