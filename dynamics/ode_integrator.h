#pragma once
// A small generic integrator over SUNDIALS CVODE (BDF, Newton, dense or banded direct solver)
// for any y' = f(t, y). SUNDIALS stays behind this header: film models implement OdeSystem with
// plain arrays, and every SUNDIALS flag is checked in one place that names the call.

#include <memory>
#include <string>

namespace xmr::dynamics {

class JacobianWriter {
 public:
  virtual ~JacobianWriter() = default;
  virtual void Set(int row, int col, double value) = 0;  // entries outside the band are ignored
};

class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual int size() const = 0;
  // Callbacks never throw: 0 = ok, > 0 = recoverable (CVODE retries with a smaller step),
  // < 0 = fatal.
  virtual int Rhs(double t, const double* y, double* ydot) noexcept = 0;
  virtual bool has_jacobian() const { return false; }
  // Writes the structurally non-zero entries of df/dy (the rest is zero).
  virtual int Jacobian(double /*t*/, const double* /*y*/, JacobianWriter& /*jac*/) noexcept {
    return -1;
  }
  // Half-bandwidth of df/dy for the banded solver; < 0 = dense.
  virtual int half_bandwidth() const { return -1; }
};

struct IntegratorOptions {
  double rtol = 1e-8;        // relative tolerance
  double atol = 1e-10;       // absolute tolerance [state unit]
  long max_steps = 1000000;  // per AdvanceTo call
  double max_step_s = 0.0;   // largest step [s]; 0 = no limit
  bool banded = true;        // use the banded solver when the system declares a bandwidth
  // Highest BDF order (1-5). BDF of order 1 and 2 is A-stable; orders 3-5 are not stable for
  // the lightly damped oscillations of precession (eigenvalues near the imaginary axis) unless
  // the step resolves them, so a slowly driven LLG film runs at order 2 with steps of a sample.
  int max_order = 5;
  bool IsValid(std::string* why) const;
};

struct IntegratorStats {
  long steps = 0, rhs_evals = 0, jac_evals = 0, newton_iters = 0, newton_fails = 0, error_fails = 0;
  // The counts of several integrators together (a film whose grains run one system each).
  IntegratorStats& operator+=(const IntegratorStats& o) {
    steps += o.steps;
    rhs_evals += o.rhs_evals;
    jac_evals += o.jac_evals;
    newton_iters += o.newton_iters;
    newton_fails += o.newton_fails;
    error_fails += o.error_fails;
    return *this;
  }
};

class CvodeIntegrator {
 public:
  CvodeIntegrator(OdeSystem& system, const IntegratorOptions& options);
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  void Reset(double t0, const double* y0);
  // Integrates to t without stepping past it and writes y(t). Throws std::runtime_error that
  // names the failing CVODE call, its flag and the time reached.
  void AdvanceTo(double t, double* y);
  double time() const;
  IntegratorStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace xmr::dynamics
