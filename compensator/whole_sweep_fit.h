#pragma once
// The whole-sweep fit of the Lagging-domain model (the default calibration method).
//
// Over the whole down-turn-up (or up-turn-down) sweep, the error e = y - x is modelled as
//   e(t) = h(x(t)) + sum_i w_i d_i(u(t)),   phi_i = i L / (2N),   w_i >= 0,
// with h the common-mode error (scale harmonics, pitch errors: the same in both directions), a
// periodic cubic B-spline in the reference position over `common_mode_periods` electrical
// periods (an AMR bridge's common mode repeats every pole pair, two periods), and d_i the
// relative lags of the play operators driven by the model input u. For a given L the problem is
// linear: h is eliminated through its normal equations and w found by non-negative least squares
// (Lawson & Hanson 1974). Samples within the first L of travel are left out, so that the unknown
// start state of the film drops out exactly (a lag forgets its start after 2 phi_i <= L).
// Standard library only.

#include <cstddef>
#include <span>
#include <vector>

namespace xmr::compensator {

struct WholeSweepFitOptions {
  int num_domains = 5;
  double period = 360.0;          // [unit]; 0 = no wrapping (then common_mode_span is used)
  int common_mode_periods = 1;    // span of h in periods (1 or 2)
  double common_mode_span = 0.0;  // span of h [unit] when period == 0; 0 = no common mode
  int knots_per_period = 36;      // B-spline knots per period of h (10 deg electrical)
};

struct WholeSweepFit {
  bool ok = false;
  double sse = 0.0;       // residual sum of squares [unit^2]
  size_t used = 0;        // samples fitted
  std::vector<double> w;  // weights, >= 0
};

// xu: unwrapped reference [unit], e: error y - x within the period [unit], u: unwrapped model
// input [unit], all one value per sample of the sweep; length: L [unit].
WholeSweepFit FitWholeSweepAtLength(std::span<const double> xu, std::span<const double> e,
                                    std::span<const double> u, double length,
                                    const WholeSweepFitOptions& options);

// The position model on top of a plain fit (weights w at L): e = h(x) + g(u) sum w_i d_i with
// g(u) = c0 + sum_{k=1..order} (a_k cos(k 2 pi u / P) + b_k sin(k 2 pi u / P)), u the model input
// (the measured angle when the output feeds the model). Linear in h and c; c unconstrained.
struct ModulationFit {
  bool ok = false;
  double sse = 0.0;
  size_t used = 0;
  std::vector<double> coefficients;  // c0, a_1, b_1, ..., a_order, b_order
};
ModulationFit FitModulationAtLength(std::span<const double> xu, std::span<const double> e,
                                    std::span<const double> u, double length,
                                    std::span<const double> w, int order,
                                    const WholeSweepFitOptions& options);

// Non-negative least squares on normal equations: minimises w'Qw/2 - r'w subject to w >= 0
// (Q symmetric positive semi-definite, n x n row-major). Lawson-Hanson active set.
std::vector<double> NonNegativeLeastSquares(const std::vector<double>& q,
                                            const std::vector<double>& r, size_t n);

}  // namespace xmr::compensator
