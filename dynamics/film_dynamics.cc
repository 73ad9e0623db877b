#include "xmrsim/dynamics/film_dynamics.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "xmrsim/sensor/llg.h"

namespace xmr::dynamics {
namespace {

// One linear segment of the schedule at a time: the integrator stops at each sample, so the
// field's kinks never fall inside a step.
struct Segment {
  double t0 = 0, t1 = 1;
  Eigen::Vector3d h0 = Eigen::Vector3d::Zero(), rate = Eigen::Vector3d::Zero();
  Eigen::Vector3d At(double t) const { return h0 + rate * (t - t0); }
  void Set(const FieldSchedule& s, size_t k) {
    t0 = s.t_s[k];
    t1 = s.t_s[k + 1];
    h0 = s.h_A_per_m[k];
    rate = (s.h_A_per_m[k + 1] - s.h_A_per_m[k]) / (t1 - t0);
  }
};

class LlgOde final : public OdeSystem {
 public:
  explicit LlgOde(const sensor::SwFilm& film) : llg_(film) {}
  int size() const override { return llg_.size(); }
  int Rhs(double t, const double* y, double* ydot) noexcept override {
    llg_.Rhs(seg.At(t), y, ydot);
    for (int i = 0; i < size(); ++i)
      if (!std::isfinite(ydot[i])) return 1;
    return 0;
  }
  bool has_jacobian() const override { return true; }
  int Jacobian(double t, const double* y, JacobianWriter& jac) noexcept override {
    llg_.Jacobian(seg.At(t), y, [&jac](int r, int c, double v) { jac.Set(r, c, v); });
    return 0;
  }
  int half_bandwidth() const override { return llg_.coupled() ? -1 : 2; }  // 3x3 diagonal blocks
  const sensor::LlgFilm& film() const { return llg_; }
  Segment seg;

 private:
  sensor::LlgFilm llg_;
};

class JaOde final : public OdeSystem {
 public:
  explicit JaOde(const sensor::JilesAthertonParams& p) : p_(p) {}
  int size() const override { return 3; }
  int Rhs(double t, const double* y, double* ydot) noexcept override {
    Eigen::Vector3d d;
    if (!sensor::JilesAthertonRate(p_, seg.At(t), Eigen::Vector3d(y[0], y[1], y[2]), seg.rate, &d))
      return 1;
    ydot[0] = d.x();
    ydot[1] = d.y();
    ydot[2] = d.z();
    return 0;
  }
  Segment seg;

 private:
  sensor::JilesAthertonParams p_;
};

}  // namespace

void FieldSchedule::Validate() const {
  if (t_s.size() != h_A_per_m.size())
    throw std::invalid_argument("field schedule: " + std::to_string(t_s.size()) + " times but " +
                                std::to_string(h_A_per_m.size()) + " fields");
  if (t_s.size() < 2) throw std::invalid_argument("field schedule: expected at least 2 samples");
  for (size_t k = 0; k < t_s.size(); ++k) {
    if (!std::isfinite(t_s[k]) || !h_A_per_m[k].allFinite())
      throw std::invalid_argument("field schedule: sample " + std::to_string(k) + " is not finite");
    if (k > 0 && !(t_s[k] > t_s[k - 1]))
      throw std::invalid_argument("field schedule: time of sample " + std::to_string(k) +
                                  " does not increase");
  }
}

// One grain of an uncoupled film, integrated on its own: its steps follow its own switching
// only, where one system for the whole film would step at every grain's.
struct LlgGrain {
  LlgGrain(const sensor::SwFilm& film, int i, const IntegratorOptions& o)
      : sw(film.options(), {film.grains()[static_cast<size_t>(i)]}), ode(sw), integ(ode, o) {}
  sensor::SwFilm sw;  // the grain alone: its energy for the adiabatic shortcut
  LlgOde ode;
  CvodeIntegrator integ;
  bool at_rest = false;  // ended the last sample at rest
  bool stale = false;    // the integrator's state lags a shortcut: reset before integrating
};

constexpr double kGamma0 = 2.211e5;  // [m/(A s)], as sensor/llg.h

// The grain's torque angle |m x H_eff| / |H_eff| and its relaxation time [s] at field h.
void RestState(const LlgGrain& g, const Eigen::Vector3d& h, const double* m, double* angle,
               double* tau) {
  const Eigen::Vector3d heff = g.ode.film().EffectiveField(0, h, m);
  const Eigen::Vector3d mv(m[0], m[1], m[2]);
  const double hn = heff.norm(), a = g.ode.film().damping();
  *angle = hn > 0 ? mv.cross(heff).norm() / (hn * mv.norm()) : HUGE_VAL;
  *tau = hn > 0 ? (1.0 + a * a) / (a * kGamma0 * hn) : HUGE_VAL;
}

struct LlgStepper::Impl {
  Impl(const sensor::SwFilm& film, const IntegratorOptions& o, const AdiabaticOptions& a)
      : ode(film), y(static_cast<size_t>(ode.size())), grains(film.size()), adiabatic(a) {
    if (sensor::LlgFilm(film).coupled() || film.size() == 1) {
      integ = std::make_unique<CvodeIntegrator>(ode, o);
      return;
    }
    for (int i = 0; i < film.size(); ++i) split.push_back(std::make_unique<LlgGrain>(film, i, o));
  }
  LlgOde ode;
  std::unique_ptr<CvodeIntegrator> integ;        // coupled grains: one system
  std::vector<std::unique_ptr<LlgGrain>> split;  // uncoupled: one system per grain
  std::vector<double> y;
  int grains;
  AdiabaticOptions adiabatic;
  long shortcuts = 0, integrated = 0;
};

LlgStepper::LlgStepper(const sensor::SwFilm& film, const IntegratorOptions& options,
                       const AdiabaticOptions& adiabatic)
    : impl_(std::make_unique<Impl>(film, options, adiabatic)) {
  if (!(adiabatic.max_relaxation_ratio >= 0) || !(adiabatic.max_relaxation_ratio < 1) ||
      !(adiabatic.settled_rad > 0))
    throw std::invalid_argument(
        "LLG adiabatic shortcut: expected 0 <= max_relaxation_ratio < 1 and settled_rad > 0");
}
LlgStepper::~LlgStepper() = default;
LlgStepper::LlgStepper(LlgStepper&&) noexcept = default;

void LlgStepper::Reset(double t0, const Eigen::Vector3d& h0,
                       const std::vector<Eigen::Vector3d>& m0) {
  if (m0.size() != static_cast<size_t>(impl_->grains))
    throw std::invalid_argument("LLG: one start direction per grain expected");
  if (!std::isfinite(t0) || !h0.allFinite())
    throw std::invalid_argument("LLG: the start time and field must be finite");
  for (int i = 0; i < impl_->grains; ++i) {
    if (!(m0[i].norm() > 0))
      throw std::invalid_argument("LLG: start direction of grain " + std::to_string(i) +
                                  " is zero");
    const Eigen::Vector3d u = m0[i].normalized();
    impl_->y[3 * i] = u.x();
    impl_->y[3 * i + 1] = u.y();
    impl_->y[3 * i + 2] = u.z();
  }
  if (impl_->integ) impl_->integ->Reset(t0, impl_->y.data());
  for (size_t i = 0; i < impl_->split.size(); ++i) {
    impl_->split[i]->integ.Reset(t0, &impl_->y[3 * i]);
    impl_->split[i]->at_rest = false;  // a start state is integrated at least once
    impl_->split[i]->stale = false;
  }
  t_ = t0;
  h_ = h0;
}

void LlgStepper::Advance(double t1, const Eigen::Vector3d& h1) {
  if (!std::isfinite(t1) || !h1.allFinite())
    throw std::invalid_argument("LLG: a sample's time or field is not finite");
  if (!(t1 > t_)) throw std::invalid_argument("LLG: the time of a sample does not increase");
  auto set = [&](Segment& seg) {
    seg.t0 = t_;
    seg.t1 = t1;
    seg.h0 = h_;
    seg.rate = (h1 - h_) / (t1 - t_);
  };
  if (impl_->integ) {
    set(impl_->ode.seg);
    impl_->integ->AdvanceTo(t1, impl_->y.data());
  }
  const double ratio = impl_->adiabatic.max_relaxation_ratio, dt = t1 - t_;
  for (size_t i = 0; i < impl_->split.size(); ++i) {
    LlgGrain& g = *impl_->split[i];
    double* m = &impl_->y[3 * i];
    if (ratio > 0 && g.at_rest) {
      double angle, tau;
      RestState(g, h_, m, &angle, &tau);
      if (tau < ratio * dt) {  // follow the minimum, unless it vanishes on the way
        bool jumped = false;
        const double th0 = std::atan2(m[1], m[0]);
        const double th = sensor::FollowMinimum(g.sw, 0, th0, h1.head<2>(), &jumped);
        if (!jumped && std::abs(th - th0) < 0.1 && std::abs(h1.z()) == 0.0) {
          m[0] = std::cos(th);
          m[1] = std::sin(th);
          m[2] = 0.0;
          g.stale = true;
          ++impl_->shortcuts;
          continue;
        }
      }
    }
    if (g.stale) {
      g.integ.Reset(t_, m);
      g.stale = false;
    }
    set(g.ode.seg);
    g.integ.AdvanceTo(t1, m);
    ++impl_->integrated;
    if (ratio > 0) {
      double angle, tau;
      RestState(g, h1, m, &angle, &tau);
      g.at_rest = angle < impl_->adiabatic.settled_rad;
    }
  }
  t_ = t1;
  h_ = h1;
}

std::vector<Eigen::Vector3d> LlgStepper::m() const {
  std::vector<Eigen::Vector3d> ms(static_cast<size_t>(impl_->grains));
  for (int i = 0; i < impl_->grains; ++i)
    ms[i] = Eigen::Vector3d(impl_->y[3 * i], impl_->y[3 * i + 1], impl_->y[3 * i + 2]).normalized();
  return ms;
}

long LlgStepper::adiabatic_steps() const { return impl_->shortcuts; }
long LlgStepper::integrated_steps() const { return impl_->integrated; }

IntegratorStats LlgStepper::stats() const {
  if (impl_->integ) return impl_->integ->stats();
  IntegratorStats total;
  for (const auto& g : impl_->split) total += g->integ.stats();
  return total;
}

LlgTrajectory IntegrateLlg(const sensor::SwFilm& film, const FieldSchedule& s,
                           const std::vector<Eigen::Vector3d>& m0,
                           const IntegratorOptions& options) {
  s.Validate();
  LlgStepper stepper(film, options);
  stepper.Reset(s.t_s[0], s.h_A_per_m[0], m0);
  LlgTrajectory out;
  out.m.push_back(stepper.m());
  for (size_t k = 0; k + 1 < s.t_s.size(); ++k) {
    stepper.Advance(s.t_s[k + 1], s.h_A_per_m[k + 1]);
    out.m.push_back(stepper.m());
  }
  out.stats = stepper.stats();
  return out;
}

struct JilesAthertonStepper::Impl {
  Impl(const sensor::JilesAthertonParams& p, const IntegratorOptions& o)
      : params(p), ode(p), integ(ode, o) {}
  sensor::JilesAthertonParams params;
  JaOde ode;
  CvodeIntegrator integ;
  double y[3] = {0, 0, 0};
};

JilesAthertonStepper::JilesAthertonStepper(const sensor::JilesAthertonParams& p,
                                           const IntegratorOptions& options) {
  std::string why;
  if (!p.IsValid(&why)) throw std::invalid_argument(why);
  impl_ = std::make_unique<Impl>(p, options);
}
JilesAthertonStepper::~JilesAthertonStepper() = default;
JilesAthertonStepper::JilesAthertonStepper(JilesAthertonStepper&&) noexcept = default;

void JilesAthertonStepper::Reset(double t0, const Eigen::Vector3d& h0, const Eigen::Vector3d& m0) {
  if (!std::isfinite(t0) || !h0.allFinite() || !m0.allFinite())
    throw std::invalid_argument("Jiles-Atherton: the start time, field and state must be finite");
  impl_->y[0] = m0.x();
  impl_->y[1] = m0.y();
  impl_->y[2] = m0.z();
  impl_->integ.Reset(t0, impl_->y);
  t_ = t0;
  h_ = h0;
  last_rate_ = Eigen::Vector3d::Zero();
  moved_ = false;
}

void JilesAthertonStepper::Advance(double t1, const Eigen::Vector3d& h1) {
  if (!std::isfinite(t1) || !h1.allFinite())
    throw std::invalid_argument("Jiles-Atherton: a sample's time or field is not finite");
  if (!(t1 > t_))
    throw std::invalid_argument("Jiles-Atherton: the time of a sample does not increase");
  Segment& seg = impl_->ode.seg;
  seg.t0 = t_;
  seg.t1 = t1;
  seg.h0 = h_;
  seg.rate = (h1 - h_) / (t1 - t_);
  if (moved_ && seg.rate.dot(last_rate_) <= 0) impl_->integ.Reset(t_, impl_->y);
  last_rate_ = seg.rate;
  moved_ = true;
  try {
    impl_->integ.AdvanceTo(t1, impl_->y);
  } catch (const std::runtime_error& e) {
    // The usual cause: |M_an - M| grew beyond k / alpha, where the 1986 equation has no solution.
    const Eigen::Vector3d m(impl_->y[0], impl_->y[1], impl_->y[2]);
    const sensor::JilesAthertonParams& p = impl_->params;
    Eigen::Vector3d man;
    Eigen::Matrix3d jan;
    sensor::Anhysteretic(p, h1 + p.alpha * m, &man, &jan);
    std::ostringstream o;
    o << "Jiles-Atherton: no solution at |H| = " << h1.norm() << " A/m (" << e.what()
      << "); |M_an - M| = " << (man - m).norm()
      << " A/m against k / alpha = " << (p.alpha > 0 ? p.k_A_per_m / p.alpha : HUGE_VAL)
      << " A/m; expected k / alpha above the largest |M_an - M| (raise k, or lower alpha or Ku)";
    throw std::runtime_error(o.str());
  }
  t_ = t1;
  h_ = h1;
}

Eigen::Vector3d JilesAthertonStepper::m_A_per_m() const {
  return {impl_->y[0], impl_->y[1], impl_->y[2]};
}
IntegratorStats JilesAthertonStepper::stats() const { return impl_->integ.stats(); }

JilesAthertonTrajectory IntegrateJilesAtherton(const sensor::JilesAthertonParams& p,
                                               const FieldSchedule& s, const Eigen::Vector3d& m0,
                                               const IntegratorOptions& options) {
  s.Validate();
  JilesAthertonStepper stepper(p, options);
  stepper.Reset(s.t_s[0], s.h_A_per_m[0], m0);
  JilesAthertonTrajectory out;
  out.m_A_per_m.push_back(m0);
  for (size_t k = 0; k + 1 < s.t_s.size(); ++k) {
    stepper.Advance(s.t_s[k + 1], s.h_A_per_m[k + 1]);
    out.m_A_per_m.push_back(stepper.m_A_per_m());
  }
  out.stats = stepper.stats();
  return out;
}

}  // namespace xmr::dynamics
