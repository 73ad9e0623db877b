#include "xmrsim/fitting/refine.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "xmrsim/compensator/angle.h"
#include "xmrsim/compensator/metrics.h"

namespace xmr::fitting {
namespace {

namespace cmp = xmr::compensator;
constexpr double kTwoPi = 6.283185307179586;

// Residuals r_k and, when requested, the row-major Jacobian blocks for u (n), w (n), c (2m+1).
void EvaluateModel(const double* u, const double* w, const double* c, int n, int m,
                   std::span<const Trace> traces, const RefineOptions& o, double* res, double* ju,
                   double* jw, double* jc) {
  std::vector<double> phi(n), eu(n), d(n), s(n), suffix(n + 1);
  double acc = 0;
  for (int i = 0; i < n; ++i) {
    eu[i] = std::exp(u[i]);
    acc += eu[i];
    phi[i] = acc;
  }
  const int nc = 2 * m + 1;
  size_t row = 0;
  for (const Trace& t : traces) {
    std::fill(d.begin(), d.end(), 0.0);
    std::fill(s.begin(), s.end(), 0.0);
    const std::vector<double>& in = o.input == cmp::ModelInput::kReference ? t.x : t.y;
    for (size_t k = 0; k < t.x.size(); ++k, ++row) {
      if (k > 0) {
        const double delta = cmp::WrapSymmetric(in[k] - in[k - 1], o.period);
        for (int i = 0; i < n; ++i) {
          const double di = d[i] - delta;
          if (di >= phi[i]) {
            d[i] = phi[i];
            s[i] = 1.0;
          } else if (di <= -phi[i]) {
            d[i] = -phi[i];
            s[i] = -1.0;
          } else {
            d[i] = di;
          }
        }
      }
      double model = c[0];
      const double ang = o.period > 0 ? kTwoPi * t.x[k] / o.period : 0.0;
      for (int h = 1; h <= m; ++h)
        model += c[2 * h - 1] * std::cos(h * ang) + c[2 * h] * std::sin(h * ang);
      for (int i = 0; i < n; ++i) model += w[i] * d[i];
      res[row] = cmp::WrapSymmetric(t.y[k] - t.x[k], o.period) - model;
      if (ju) {
        suffix[n] = 0;
        for (int i = n - 1; i >= 0; --i) suffix[i] = suffix[i + 1] + w[i] * s[i];
        for (int j = 0; j < n; ++j) ju[row * n + j] = -eu[j] * suffix[j];
      }
      if (jw)
        for (int i = 0; i < n; ++i) jw[row * n + i] = -d[i];
      if (jc) {
        jc[row * nc] = -1.0;
        for (int h = 1; h <= m; ++h) {
          jc[row * nc + 2 * h - 1] = -std::cos(h * ang);
          jc[row * nc + 2 * h] = -std::sin(h * ang);
        }
      }
    }
  }
}

class LaggingCost final : public ceres::CostFunction {
 public:
  LaggingCost(int n, int m, std::span<const Trace> traces, const RefineOptions& o)
      : n_(n), m_(m), traces_(traces), o_(o) {
    size_t rows = 0;
    for (const auto& t : traces) rows += t.x.size();
    set_num_residuals(static_cast<int>(rows));
    mutable_parameter_block_sizes()->assign({n, n, 2 * m + 1});
  }
  bool Evaluate(double const* const* p, double* res, double** jac) const override {
    EvaluateModel(p[0], p[1], p[2], n_, m_, traces_, o_, res, jac ? jac[0] : nullptr,
                  jac ? jac[1] : nullptr, jac ? jac[2] : nullptr);
    return true;
  }

 private:
  int n_, m_;
  std::span<const Trace> traces_;
  RefineOptions o_;
};

std::string Validate(const cmp::LaggingDomainParams& p, std::span<const Trace> traces,
                     const RefineOptions& o) {
  std::string why;
  if (!p.IsValid(&why)) return "initial parameters: " + why;
  if (traces.empty()) return "no calibration data";
  for (size_t i = 0; i < traces.size(); ++i) {
    if (traces[i].x.size() != traces[i].y.size() || traces[i].x.size() < 3)
      return "trace " + std::to_string(i) + ": x and y must have the same length (>= 3)";
    for (size_t k = 0; k < traces[i].x.size(); ++k)
      if (!std::isfinite(traces[i].x[k]) || !std::isfinite(traces[i].y[k]))
        return "trace " + std::to_string(i) + ": sample " + std::to_string(k) + " is not finite";
  }
  if (o.harmonics < 0 || o.max_iterations < 1)
    return "harmonics must be >= 0 and max_iterations >= 1";
  return "";
}

std::vector<double> LogIncrements(const std::vector<double>& phi) {
  std::vector<double> u(phi.size());
  for (size_t i = 0; i < phi.size(); ++i) u[i] = std::log(i == 0 ? phi[0] : phi[i] - phi[i - 1]);
  return u;
}

}  // namespace

double Objective(const cmp::LaggingDomainParams& p, std::span<const Trace> traces,
                 const RefineOptions& o) {
  const int n = p.num_domains(), m = o.harmonics, nc = 2 * m + 1;
  const std::vector<double> u = LogIncrements(p.phi);
  const std::vector<double> c0(nc, 0.0);
  size_t rows = 0;
  for (const auto& t : traces) rows += t.x.size();
  Eigen::VectorXd r(rows);
  Eigen::MatrixXd jc(rows, nc);
  // h by linear least squares: r - J_c dc, J_c = -[1, cos, sin, ...].
  std::vector<double> jrow(rows * nc);
  EvaluateModel(u.data(), p.w.data(), c0.data(), n, m, traces, o, r.data(), nullptr, nullptr,
                jrow.data());
  for (size_t k = 0; k < rows; ++k)
    for (int j = 0; j < nc; ++j) jc(k, j) = jrow[k * nc + j];
  const Eigen::VectorXd dc = jc.colPivHouseholderQr().solve(r);
  return 0.5 * (r - jc * dc).squaredNorm();
}

RefineSummary Refine(const cmp::LaggingDomainParams& initial, std::span<const Trace> traces,
                     const RefineOptions& o) {
  RefineSummary out;
  out.params = initial;
  out.message = Validate(initial, traces, o);
  if (!out.message.empty()) return out;
  const int n = initial.num_domains(), m = o.harmonics;
  std::vector<double> u = LogIncrements(initial.phi), w = initial.w, c(2 * m + 1, 0.0);
  if (o.nonnegative_weights)
    for (auto& wi : w) wi = std::max(wi, 0.0);
  out.initial_cost = Objective(initial, traces, o);
  ceres::Problem problem;
  problem.AddResidualBlock(new LaggingCost(n, m, traces, o), nullptr, u.data(), w.data(), c.data());
  if (!o.refine_lags) problem.SetParameterBlockConstant(u.data());
  if (o.nonnegative_weights)
    for (int i = 0; i < n; ++i) problem.SetParameterLowerBound(w.data(), i, 0.0);
  for (int i = 0; i < n; ++i)
    problem.SetParameterUpperBound(u.data(), i, std::log(o.period > 0 ? o.period / 2 : 1e300));
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;  // few columns, many rows
  so.max_num_iterations = o.max_iterations;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-14;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &problem, &sum);
  out.iterations = static_cast<int>(sum.iterations.size());
  cmp::LaggingDomainParams refined;
  refined.period = initial.period;
  double acc = 0;
  for (int i = 0; i < n; ++i) {
    acc += std::exp(u[i]);
    refined.phi.push_back(acc);
  }
  refined.w = w;
  // Two lags that converged onto each other (a step exp(u_i) below the sum's rounding) are one
  // play operator: merged, with their weights added, the model is the same and valid again.
  refined = cmp::MergeEqualLags(refined);
  std::string why;
  const bool usable = sum.IsSolutionUsable() && refined.IsValid(&why);
  const double final_cost = usable ? Objective(refined, traces, o) : HUGE_VAL;
  if (usable && final_cost <= out.initial_cost) {
    out.params = refined;
    out.final_cost = final_cost;
    out.harmonic_coefficients = c;
    out.success = true;
    out.message =
        sum.termination_type == ceres::CONVERGENCE ? "converged" : "stopped: " + sum.message;
  } else {  // never worse than the start
    out.final_cost = out.initial_cost;
    out.success = usable;
    out.message = usable ? "no improvement; kept the initial parameters"
                         : "refinement failed: " + sum.message + why;
  }
  return out;
}

std::string RefineSummary::BriefReport() const {
  std::ostringstream s;
  s.precision(6);
  s << "refinement: " << message << ", objective " << initial_cost << " -> " << final_cost << " in "
    << iterations << " iterations\n";
  for (int i = 0; i < params.num_domains(); ++i)
    s << "  domain " << i + 1 << ": phi = " << params.phi[i] << ", w = " << params.w[i] << "\n";
  return s.str();
}

SelectionSummary SelectAndRefine(const Trace& cal, const Trace& hold,
                                 const cmp::CalibrationOptions& po, const SelectionOptions& o) {
  SelectionSummary s;
  s.paper = cmp::Calibrate(cal.x, cal.y, po);
  if (!s.paper.success) {
    s.message = "the paper's calibration failed: " + s.paper.message;
    return s;
  }
  cmp::HmeOptions ho;
  ho.period = po.period;
  const auto whole = cmp::ComputeHme(hold.x, hold.y, ho);
  if (!whole.valid) {
    s.message = "held-out data: " + whole.message;
    return s;
  }
  // Every candidate first, then all rated on the same warm part of the held-out log
  // (compensator/held_out.h): a log that starts magnetized is not judged by its start.
  struct Candidate {
    int n;
    double length;
    RefineSummary r;
  };
  std::vector<Candidate> candidates;
  const Trace traces[] = {cal};
  for (int n = 1; n <= o.max_domains; ++n) {
    for (double f : o.length_factors) {
      cmp::CalibrationOptions co = po;
      co.num_domains = n;
      co.length = s.paper.length * f;
      co.min_self_check_gain = -HUGE_VAL;  // a raw fit: the held-out data judges the candidates
      if (po.period > 0 && co.length >= po.period) continue;
      const auto c = cmp::Calibrate(cal.x, cal.y, co);
      if (!c.success) continue;
      RefineOptions ro = o.refine;
      ro.input = po.input;
      ro.period = po.period;
      const RefineSummary r = Refine(c.params, traces, ro);
      if (!r.success) continue;
      candidates.push_back({n, co.length, r});
    }
  }
  std::vector<cmp::LaggingDomainParams> models{s.paper.params};
  for (const Candidate& c : candidates) models.push_back(c.r.params);
  s.holdout_start = cmp::FindWarmStart(hold.y, po.period, cmp::ForgettingTravel(models, o.mode));
  const size_t from = s.holdout_start.first_rated;
  auto hme_after = [&](const cmp::LaggingDomainParams& p) {
    std::vector<double> yc(hold.y.size());
    cmp::CompensateLog(p, o.mode, hold.y, yc, {});
    return cmp::HmeFrom(hold.x, yc, from, ho).hme;
  };
  const auto before = cmp::HmeFrom(hold.x, hold.y, from, ho);
  if (!before.valid) {
    s.message = "held-out data from sample " + std::to_string(from) + ": " + before.message;
    return s;
  }
  s.holdout_hme_before = before.hme;
  s.holdout_hme_paper = hme_after(s.paper.params);
  double best = HUGE_VAL;
  for (const Candidate& c : candidates) {
    ++s.candidates;
    const double h = hme_after(c.r.params);
    // A near-equal candidate (within 1e-9 relative) does not displace a simpler one.
    if (h < best * (1 - 1e-9)) {
      best = h;
      s.refined = c.r;
      s.domains = c.n;
      s.length = c.length;
    }
  }
  if (s.candidates == 0) {
    s.message = "no candidate (N, L) could be calibrated and refined";
    return s;
  }
  s.holdout_hme_refined = best;
  // The three candidates on held-out data; a tie goes to the simpler model.
  cmp::LaggingDomainParams none = s.paper.params;
  std::fill(none.w.begin(), none.w.end(), 0.0);
  s.choice = Choice::kNone;
  s.chosen = none;
  s.holdout_hme_chosen = s.holdout_hme_before;
  if (s.holdout_hme_paper < s.holdout_hme_chosen) {
    s.choice = Choice::kPaper;
    s.chosen = s.paper.params;
    s.holdout_hme_chosen = s.holdout_hme_paper;
  }
  if (s.holdout_hme_refined < s.holdout_hme_chosen) {
    s.choice = Choice::kRefined;
    s.chosen = s.refined.params;
    s.holdout_hme_chosen = s.holdout_hme_refined;
  }
  s.success = true;
  s.message = "ok";
  return s;
}

const char* ToString(Choice c) {
  switch (c) {
    case Choice::kRefined:
      return "refined";
    case Choice::kPaper:
      return "paper";
    case Choice::kNone:
      return "none";
  }
  return "?";
}

std::string SelectionSummary::BriefReport() const {
  std::ostringstream r;
  r.precision(5);
  if (!success) return "refinement failed: " + message + "\n";
  r << "refinement: " << candidates << " candidates; the best refined one has N = " << domains
    << ", L = " << length << " (objective " << refined.initial_cost << " -> " << refined.final_cost
    << ")\n";
  r << "  held-out log " << holdout_start.Describe() << "\n";
  r << "  held-out HME: before " << holdout_hme_before << ", paper calibration "
    << holdout_hme_paper << " (gain " << 100 * cmp::Gain(holdout_hme_before, holdout_hme_paper)
    << " %), refined " << holdout_hme_refined << " (gain "
    << 100 * cmp::Gain(holdout_hme_before, holdout_hme_refined) << " %); chose " << ToString(choice)
    << (choice == Choice::kNone ? " (no compensation)" : "") << " (N = " << chosen.num_domains()
    << ")\n";
  return r.str();
}

}  // namespace xmr::fitting
