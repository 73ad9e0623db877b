// LLG right-hand side and its analytic Jacobian (the integration itself: tests/sim).
#include "xmrsim/sensor/llg.h"

#include <gtest/gtest.h>

#include <random>

namespace xmr::sensor {
namespace {

std::vector<double> RandomState(int k, uint64_t seed, double radius = 1.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n;
  std::vector<double> m(3 * k);
  for (int i = 0; i < k; ++i) {
    Eigen::Vector3d v(n(rng), n(rng), n(rng));
    v = radius * v.normalized();
    m[3 * i] = v.x();
    m[3 * i + 1] = v.y();
    m[3 * i + 2] = v.z();
  }
  return m;
}

class LlgJacobian : public ::testing::TestWithParam<double> {};

TEST_P(LlgJacobian, MatchesFiniteDifferences) {
  FilmOptions o;
  o.grains = 4;
  o.coupling_A_per_m = GetParam();
  o.damping = 0.1;
  const SwFilm film(o);
  const LlgFilm llg(film);
  const Eigen::Vector3d h(900, -300, 50);
  const auto m = RandomState(4, 5, 1.02);  // off the sphere too: the norm penalty is included
  const int n = llg.size();
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(n, n), fd(n, n);
  llg.Jacobian(h, m.data(), [&](int r, int c, double v) { j(r, c) = v; });
  std::vector<double> f1(n), f2(n);
  for (int c = 0; c < n; ++c) {
    auto mp = m, mm = m;
    const double e = 1e-6;
    mp[c] += e;
    mm[c] -= e;
    llg.Rhs(h, mp.data(), f1.data());
    llg.Rhs(h, mm.data(), f2.data());
    for (int r = 0; r < n; ++r) fd(r, c) = (f1[r] - f2[r]) / (2 * e);
  }
  EXPECT_LT((j - fd).norm() / fd.norm(), 1e-7);
}

INSTANTIATE_TEST_SUITE_P(Coupling, LlgJacobian, ::testing::Values(0.0, 250.0));

TEST(Llg, RightHandSideIsTangentOnTheSphere) {
  FilmOptions o;
  o.grains = 8;
  const SwFilm film(o);
  const LlgFilm llg(film);
  const auto m = RandomState(8, 9);
  std::vector<double> f(llg.size());
  llg.Rhs({500, 200, 0}, m.data(), f.data());
  for (int i = 0; i < 8; ++i) {
    const double dot =
        m[3 * i] * f[3 * i] + m[3 * i + 1] * f[3 * i + 1] + m[3 * i + 2] * f[3 * i + 2];
    EXPECT_NEAR(dot, 0.0, 1e-6 * Eigen::Map<Eigen::Vector3d>(&f[3 * i]).norm());
  }
}

}  // namespace
}  // namespace xmr::sensor
