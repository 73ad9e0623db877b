#include "compensator/whole_sweep_fit.h"

#include <algorithm>
#include <cmath>

namespace xmr::compensator {
namespace {

// Relative ridge added to the normal equations of h: keeps a knot without data (a sweep that
// does not cover the whole common-mode span) from making them singular, far below the data's
// own weight.
constexpr double kCommonModeRidge = 1e-13;

// Solves the symmetric positive definite system A x = b (n x n, row-major) for several right
// sides at once (b: n x m, row-major, overwritten by x) by Cholesky. Returns false when A is
// not positive definite.
bool CholeskySolve(std::vector<double> a, size_t n, std::vector<double>& b, size_t m) {
  for (size_t j = 0; j < n; ++j) {
    double d = a[j * n + j];
    for (size_t k = 0; k < j; ++k) d -= a[j * n + k] * a[j * n + k];
    if (!(d > 0)) return false;
    const double l = std::sqrt(d);
    a[j * n + j] = l;
    for (size_t i = j + 1; i < n; ++i) {
      double s = a[i * n + j];
      for (size_t k = 0; k < j; ++k) s -= a[i * n + k] * a[j * n + k];
      a[i * n + j] = s / l;
    }
  }
  for (size_t c = 0; c < m; ++c) {
    for (size_t i = 0; i < n; ++i) {  // L y = b
      double s = b[i * m + c];
      for (size_t k = 0; k < i; ++k) s -= a[i * n + k] * b[k * m + c];
      b[i * m + c] = s / a[i * n + i];
    }
    for (size_t i = n; i-- > 0;) {  // L' x = y
      double s = b[i * m + c];
      for (size_t k = i + 1; k < n; ++k) s -= a[k * n + i] * b[k * m + c];
      b[i * m + c] = s / a[i * n + i];
    }
  }
  return true;
}

}  // namespace

std::vector<double> NonNegativeLeastSquares(const std::vector<double>& q,
                                            const std::vector<double>& r, size_t n) {
  std::vector<double> w(n, 0.0), z(n, 0.0);
  std::vector<char> passive(n, 0);
  double scale = 0;
  for (size_t i = 0; i < n; ++i) scale = std::max(scale, std::abs(r[i]));
  const double tol = 1e-12 * std::max(scale, 1e-300);
  // Solves the passive set's equations; a tiny ridge keeps near-duplicate columns solvable.
  auto solve_passive = [&] {
    std::vector<size_t> idx;
    for (size_t i = 0; i < n; ++i)
      if (passive[i]) idx.push_back(i);
    const size_t p = idx.size();
    std::vector<double> a(p * p), b(p);
    double trace = 0;
    for (size_t i = 0; i < p; ++i) {
      for (size_t j = 0; j < p; ++j) a[i * p + j] = q[idx[i] * n + idx[j]];
      b[i] = r[idx[i]];
      trace += a[i * p + i];
    }
    std::fill(z.begin(), z.end(), 0.0);
    if (p == 0) return;
    std::vector<double> x = b;
    if (!CholeskySolve(a, p, x, 1)) {  // near-duplicate columns: a tiny ridge makes it solvable
      for (size_t i = 0; i < p; ++i) a[i * p + i] += 1e-12 * trace / static_cast<double>(p);
      x = b;
      if (!CholeskySolve(a, p, x, 1)) return;
    }
    b = x;
    for (size_t i = 0; i < p; ++i) z[idx[i]] = b[i];
  };
  for (size_t outer = 0; outer < 3 * n + 3; ++outer) {
    // The most promising constrained weight: the largest gradient of the objective's descent.
    size_t best = n;
    double gmax = tol;
    for (size_t j = 0; j < n; ++j) {
      if (passive[j]) continue;
      double g = r[j];
      for (size_t k = 0; k < n; ++k) g -= q[j * n + k] * w[k];
      if (g > gmax) gmax = g, best = j;
    }
    if (best == n) break;
    passive[best] = 1;
    for (size_t inner = 0; inner < 3 * n + 3; ++inner) {
      solve_passive();
      bool feasible = true;
      for (size_t i = 0; i < n; ++i) feasible = feasible && (!passive[i] || z[i] > 0);
      if (feasible) {
        w = z;
        break;
      }
      // Step towards z until the first weight reaches 0; that weight leaves the passive set.
      double alpha = 1.0;
      for (size_t i = 0; i < n; ++i)
        if (passive[i] && z[i] <= 0) alpha = std::min(alpha, w[i] / (w[i] - z[i]));
      for (size_t i = 0; i < n; ++i) {
        w[i] += alpha * (z[i] - w[i]);
        if (passive[i] && w[i] <= 1e-15 * std::max(1.0, std::abs(w[i]))) {
          passive[i] = 0;
          w[i] = 0.0;
        }
      }
    }
  }
  return w;
}

WholeSweepFit FitWholeSweepAtLength(std::span<const double> xu, std::span<const double> e,
                                    std::span<const double> u, double length,
                                    const WholeSweepFitOptions& o) {
  WholeSweepFit f;
  const size_t n = xu.size(), nd = static_cast<size_t>(o.num_domains);
  if (n < 2 || nd == 0 || !(length > 0) || e.size() != n || u.size() != n) return f;
  const double span =
      o.period > 0 ? o.period * std::max(1, o.common_mode_periods) : o.common_mode_span;
  const size_t m =
      span > 0
          ? static_cast<size_t>(std::max(
                4, o.knots_per_period * (o.period > 0 ? std::max(1, o.common_mode_periods) : 1)))
          : 1;  // without a span: a constant offset only
  std::vector<double> phi(nd), d(nd, 0.0);
  for (size_t i = 0; i < nd; ++i) phi[i] = static_cast<double>(i + 1) * length / (2.0 * nd);
  // Normal equations of [A_h A_w]: H = A_h'A_h (m x m), C = A_h'A_w (m x nd), Q = A_w'A_w,
  // bh = A_h'e, bw = A_w'e, bb = e'e.
  std::vector<double> H(m * m, 0.0), C(m * nd, 0.0), Q(nd * nd, 0.0), bh(m, 0.0), bw(nd, 0.0);
  double bb = 0;
  double travel = 0;  // largest distance of u from its start so far
  size_t cols[4];
  double vals[4];
  for (size_t k = 0; k < n; ++k) {
    if (k > 0) {
      const double delta = u[k] - u[k - 1];
      for (size_t i = 0; i < nd; ++i) d[i] = std::min(std::max(d[i] - delta, -phi[i]), phi[i]);
    }
    travel = std::max(travel, std::abs(u[k] - u[0]));
    if (travel < length) continue;  // the start state has not yet been forgotten
    size_t nb = 1;
    if (m == 1) {
      cols[0] = 0, vals[0] = 1.0;
    } else {  // uniform periodic cubic B-spline: four bases per position
      double t = std::fmod(xu[k], span);
      if (t < 0) t += span;
      t = t / span * static_cast<double>(m);
      const double jf = std::floor(t), fr = t - jf;
      const size_t j = static_cast<size_t>(jf) % m;
      const double f2 = fr * fr, f3 = f2 * fr;
      vals[0] = (1 - fr) * (1 - fr) * (1 - fr) / 6.0;
      vals[1] = (3 * f3 - 6 * f2 + 4) / 6.0;
      vals[2] = (-3 * f3 + 3 * f2 + 3 * fr + 1) / 6.0;
      vals[3] = f3 / 6.0;
      for (size_t b = 0; b < 4; ++b) cols[b] = (j + m - 1 + b) % m;
      nb = 4;
    }
    const double ek = e[k];
    for (size_t a = 0; a < nb; ++a) {
      for (size_t b = 0; b < nb; ++b) H[cols[a] * m + cols[b]] += vals[a] * vals[b];
      for (size_t i = 0; i < nd; ++i) C[cols[a] * nd + i] += vals[a] * d[i];
      bh[cols[a]] += vals[a] * ek;
    }
    for (size_t i = 0; i < nd; ++i) {
      for (size_t j2 = 0; j2 < nd; ++j2) Q[i * nd + j2] += d[i] * d[j2];
      bw[i] += d[i] * ek;
    }
    bb += ek * ek;
    ++f.used;
  }
  if (f.used < nd + m) return f;
  double trace = 0;
  for (size_t a = 0; a < m; ++a) trace += H[a * m + a];
  for (size_t a = 0; a < m; ++a) H[a * m + a] += kCommonModeRidge * trace / static_cast<double>(m);
  // Eliminate h: X = H^-1 [C | bh].
  std::vector<double> X(m * (nd + 1));
  for (size_t a = 0; a < m; ++a) {
    for (size_t i = 0; i < nd; ++i) X[a * (nd + 1) + i] = C[a * nd + i];
    X[a * (nd + 1) + nd] = bh[a];
  }
  if (!CholeskySolve(H, m, X, nd + 1)) return f;
  std::vector<double> Qr(nd * nd), rr(nd);
  double sse0 = bb;
  for (size_t a = 0; a < m; ++a) sse0 -= bh[a] * X[a * (nd + 1) + nd];
  for (size_t i = 0; i < nd; ++i) {
    double ri = bw[i];
    for (size_t a = 0; a < m; ++a) ri -= C[a * nd + i] * X[a * (nd + 1) + nd];
    rr[i] = ri;
    for (size_t j2 = 0; j2 < nd; ++j2) {
      double qij = Q[i * nd + j2];
      for (size_t a = 0; a < m; ++a) qij -= C[a * nd + i] * X[a * (nd + 1) + j2];
      Qr[i * nd + j2] = qij;
    }
  }
  f.w = NonNegativeLeastSquares(Qr, rr, nd);
  double sse = sse0;
  for (size_t i = 0; i < nd; ++i) {
    sse -= 2.0 * f.w[i] * rr[i];
    for (size_t j2 = 0; j2 < nd; ++j2) sse += f.w[i] * Qr[i * nd + j2] * f.w[j2];
  }
  f.sse = std::max(0.0, sse);
  f.ok = true;
  return f;
}

}  // namespace xmr::compensator
