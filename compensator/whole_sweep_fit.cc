#include "xmrsim/compensator/whole_sweep_fit.h"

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
// not positive definite. The factor keeps A's envelope: L[i][k] = 0 left of row i's first
// nonzero, so the sums start there. Only exact zeros are skipped, so the result has the bits
// of the full sums; the common-mode spline's normal equations are a periodic band (four
// B-splines per row, the wrap in the last rows), which this makes O(n^2) instead of O(n^3)
// (the wrap rows and the back substitution's tests stay O(n^2)).
bool CholeskySolve(std::vector<double> a, size_t n, std::vector<double>& b, size_t m) {
  std::vector<size_t> first(n);
  for (size_t i = 0; i < n; ++i) {
    size_t k = 0;
    while (k < i && a[i * n + k] == 0.0) ++k;
    first[i] = k;
  }
  for (size_t j = 0; j < n; ++j) {
    double d = a[j * n + j];
    for (size_t k = first[j]; k < j; ++k) d -= a[j * n + k] * a[j * n + k];
    if (!(d > 0)) return false;
    const double l = std::sqrt(d);
    a[j * n + j] = l;
    for (size_t i = j + 1; i < n; ++i) {
      if (first[i] > j) continue;  // outside the envelope: stays 0
      double s = a[i * n + j];
      for (size_t k = std::max(first[i], first[j]); k < j; ++k) s -= a[i * n + k] * a[j * n + k];
      a[i * n + j] = s / l;
    }
  }
  for (size_t c = 0; c < m; ++c) {
    for (size_t i = 0; i < n; ++i) {  // L y = b
      double s = b[i * m + c];
      for (size_t k = first[i]; k < i; ++k) s -= a[i * n + k] * b[k * m + c];
      b[i * m + c] = s / a[i * n + i];
    }
    for (size_t i = n; i-- > 0;) {  // L' x = y
      double s = b[i * m + c];
      for (size_t k = i + 1; k < n; ++k)
        if (first[k] <= i) s -= a[k * n + i] * b[k * m + c];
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

namespace {

// The normal equations of e ~ A_h c + A_f v (h the common-mode spline, f the fitted features),
// accumulated row by row, and h eliminated: the reduced system Qr v = rr and the residual of h
// alone, sse0. Qr, rr and sse0 give the residual of any v: sse0 - 2 v'rr + v'Qr v.
struct NormalEquations {
  size_t m, nf;
  std::vector<double> H, C, Q, bh, bf;
  double bb = 0;
  size_t rows = 0;
  NormalEquations(size_t m_, size_t nf_)
      : m(m_), nf(nf_), H(m_ * m_), C(m_ * nf_), Q(nf_ * nf_), bh(m_), bf(nf_) {}
  void Add(const size_t* cols, const double* vals, size_t nb, const double* f, double e) {
    for (size_t a = 0; a < nb; ++a) {
      for (size_t b = 0; b < nb; ++b) H[cols[a] * m + cols[b]] += vals[a] * vals[b];
      for (size_t i = 0; i < nf; ++i) C[cols[a] * nf + i] += vals[a] * f[i];
      bh[cols[a]] += vals[a] * e;
    }
    for (size_t i = 0; i < nf; ++i) {
      for (size_t j = 0; j < nf; ++j) Q[i * nf + j] += f[i] * f[j];
      bf[i] += f[i] * e;
    }
    bb += e * e;
    ++rows;
  }
  bool Reduce(std::vector<double>* qr, std::vector<double>* rr, double* sse0) {
    double trace = 0;
    for (size_t a = 0; a < m; ++a) trace += H[a * m + a];
    for (size_t a = 0; a < m; ++a)
      H[a * m + a] += kCommonModeRidge * trace / static_cast<double>(m);
    std::vector<double> X(m * (nf + 1));  // H^-1 [C | bh]
    for (size_t a = 0; a < m; ++a) {
      for (size_t i = 0; i < nf; ++i) X[a * (nf + 1) + i] = C[a * nf + i];
      X[a * (nf + 1) + nf] = bh[a];
    }
    if (!CholeskySolve(H, m, X, nf + 1)) return false;
    qr->assign(nf * nf, 0.0);
    rr->assign(nf, 0.0);
    *sse0 = bb;
    for (size_t a = 0; a < m; ++a) *sse0 -= bh[a] * X[a * (nf + 1) + nf];
    for (size_t i = 0; i < nf; ++i) {
      double ri = bf[i];
      for (size_t a = 0; a < m; ++a) ri -= C[a * nf + i] * X[a * (nf + 1) + nf];
      (*rr)[i] = ri;
      for (size_t j = 0; j < nf; ++j) {
        double q = Q[i * nf + j];
        for (size_t a = 0; a < m; ++a) q -= C[a * nf + i] * X[a * (nf + 1) + j];
        (*qr)[i * nf + j] = q;
      }
    }
    return true;
  }
};

// The common-mode span [unit] and its number of spline coefficients (1: a constant only).
void CommonModeBasis(const WholeSweepFitOptions& o, double* span, size_t* m) {
  const int periods = std::max(1, o.common_mode_periods);
  *span = o.period > 0 ? o.period * periods : o.common_mode_span;
  *m = *span > 0
           ? static_cast<size_t>(std::max(4, o.knots_per_period * (o.period > 0 ? periods : 1)))
           : 1;
}

// The spline bases of position x: four (uniform periodic cubic B-spline) or the constant.
size_t SplineRow(double x, double span, size_t m, size_t* cols, double* vals) {
  if (m == 1) {
    cols[0] = 0, vals[0] = 1.0;
    return 1;
  }
  double t = std::fmod(x, span);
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
  return 4;
}

// Runs the play operators of lags phi_i = i L / (2N) along u from a neutral start and calls
// sample(k, d) at every sample past the first L of travel (the start state forgotten).
template <typename F>
void ForEachSettledSample(std::span<const double> u, size_t nd, double length, F&& sample) {
  std::vector<double> phi(nd), d(nd, 0.0);
  for (size_t i = 0; i < nd; ++i) phi[i] = static_cast<double>(i + 1) * length / (2.0 * nd);
  double travel = 0;
  for (size_t k = 0; k < u.size(); ++k) {
    if (k > 0) {
      const double delta = u[k] - u[k - 1];
      for (size_t i = 0; i < nd; ++i) d[i] = std::min(std::max(d[i] - delta, -phi[i]), phi[i]);
    }
    travel = std::max(travel, std::abs(u[k] - u[0]));
    if (travel >= length) sample(k, d);
  }
}

}  // namespace

WholeSweepFit FitWholeSweepAtLength(std::span<const double> xu, std::span<const double> e,
                                    std::span<const double> u, double length,
                                    const WholeSweepFitOptions& o) {
  WholeSweepFit f;
  const size_t n = xu.size(), nd = static_cast<size_t>(o.num_domains);
  if (n < 2 || nd == 0 || !(length > 0) || e.size() != n || u.size() != n) return f;
  double span;
  size_t m;
  CommonModeBasis(o, &span, &m);
  NormalEquations ne(m, nd);
  size_t cols[4];
  double vals[4];
  ForEachSettledSample(u, nd, length, [&](size_t k, const std::vector<double>& d) {
    const size_t nb = SplineRow(xu[k], span, m, cols, vals);
    ne.Add(cols, vals, nb, d.data(), e[k]);
  });
  f.used = ne.rows;
  std::vector<double> qr, rr;
  double sse0 = 0;
  if (f.used < nd + m || !ne.Reduce(&qr, &rr, &sse0)) return f;
  f.w = NonNegativeLeastSquares(qr, rr, nd);
  double sse = sse0;
  for (size_t i = 0; i < nd; ++i) {
    sse -= 2.0 * f.w[i] * rr[i];
    for (size_t j = 0; j < nd; ++j) sse += f.w[i] * qr[i * nd + j] * f.w[j];
  }
  f.sse = std::max(0.0, sse);
  f.ok = true;
  return f;
}

ModulationFit FitModulationAtLength(std::span<const double> xu, std::span<const double> e,
                                    std::span<const double> u, double length,
                                    std::span<const double> w, int order,
                                    const WholeSweepFitOptions& o) {
  ModulationFit f;
  const size_t n = xu.size(), nd = w.size(), nf = 1 + 2 * static_cast<size_t>(std::max(0, order));
  if (n < 2 || nd == 0 || !(o.period > 0) || e.size() != n || u.size() != n) return f;
  double span;
  size_t m;
  CommonModeBasis(o, &span, &m);
  NormalEquations ne(m, nf);
  size_t cols[4];
  double vals[4];
  std::vector<double> feat(nf);
  const double k_angle = 2.0 * 3.14159265358979323846 / o.period;
  ForEachSettledSample(u, nd, length, [&](size_t k, const std::vector<double>& d) {
    double est = 0;  // the plain model's estimate sum w_i d_i
    for (size_t i = 0; i < nd; ++i) est += w[i] * d[i];
    const double th = k_angle * u[k];
    feat[0] = est;
    for (int h = 1; h <= order; ++h) {
      feat[2 * h - 1] = est * std::cos(h * th);
      feat[2 * h] = est * std::sin(h * th);
    }
    const size_t nb = SplineRow(xu[k], span, m, cols, vals);
    ne.Add(cols, vals, nb, feat.data(), e[k]);
  });
  std::vector<double> qr, rr;
  double sse0 = 0;
  if (ne.rows < nf + m || !ne.Reduce(&qr, &rr, &sse0)) return f;
  std::vector<double> c = rr;  // unconstrained: Qr c = rr
  if (!CholeskySolve(qr, nf, c, 1)) return f;
  double sse = sse0;
  for (size_t i = 0; i < nf; ++i) {
    sse -= 2.0 * c[i] * rr[i];
    for (size_t j = 0; j < nf; ++j) sse += c[i] * qr[i * nf + j] * c[j];
  }
  f.sse = std::max(0.0, sse);
  f.used = ne.rows;
  f.coefficients = c;
  f.ok = true;
  return f;
}

}  // namespace xmr::compensator
