#include "xmrsim/dynamics/ode_integrator.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace xmr::dynamics {
namespace {

std::string FlagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string s = name ? name : "unknown";
  std::free(name);
  return s;
}

void Check(int flag, const char* call) {
  if (flag < 0) {
    std::ostringstream m;
    m << "CVODE: " << call << " failed with flag " << flag << " (" << FlagName(flag) << ")";
    throw std::runtime_error(m.str());
  }
}

template <typename T>
T* CheckPtr(T* p, const char* call) {
  if (!p)
    throw std::runtime_error(std::string("CVODE: ") + call +
                             " returned no object (out of memory?)");
  return p;
}

class DenseWriter final : public JacobianWriter {
 public:
  explicit DenseWriter(SUNMatrix j) : j_(j) {}
  void Set(int r, int c, double v) override { SM_ELEMENT_D(j_, r, c) = v; }

 private:
  SUNMatrix j_;
};

class BandWriter final : public JacobianWriter {
 public:
  BandWriter(SUNMatrix j, int bw) : j_(j), bw_(bw) {}
  void Set(int r, int c, double v) override {
    if (std::abs(r - c) <= bw_) SM_ELEMENT_B(j_, r, c) = v;
  }

 private:
  SUNMatrix j_;
  int bw_;
};

}  // namespace

bool IntegratorOptions::IsValid(std::string* why) const {
  std::string m;
  if (!(rtol > 0) || !(atol > 0))
    m = "integrator tolerances must be > 0";
  else if (max_steps < 1)
    m = "integrator max_steps must be >= 1";
  else if (!(max_step_s >= 0))
    m = "integrator max_step_s must be >= 0";
  else if (max_order < 1 || max_order > 5)
    m = "integrator max_order = " + std::to_string(max_order) + "; expected 1 to 5";
  if (why) *why = m;
  return m.empty();
}

struct CvodeIntegrator::Impl {
  OdeSystem& sys;
  IntegratorOptions opt;
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  SUNMatrix a = nullptr;
  SUNLinearSolver ls = nullptr;
  int bw = -1;
  bool initialized = false;

  Impl(OdeSystem& s, const IntegratorOptions& o) : sys(s), opt(o) {}
  ~Impl() {
    if (mem) CVodeFree(&mem);
    if (ls) SUNLinSolFree(ls);
    if (a) SUNMatDestroy(a);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }

  static int RhsFn(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    return self->sys.Rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  }
  static int JacFn(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix j, void* user, N_Vector,
                   N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    if (SUNMatZero(j) != 0) return -1;
    if (self->bw >= 0) {
      BandWriter w(j, self->bw);
      return self->sys.Jacobian(t, N_VGetArrayPointer(y), w);
    }
    DenseWriter w(j);
    return self->sys.Jacobian(t, N_VGetArrayPointer(y), w);
  }
};

CvodeIntegrator::CvodeIntegrator(OdeSystem& system, const IntegratorOptions& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  auto& m = *impl_;
  const int n = system.size();
  if (n < 1) throw std::invalid_argument("ODE system has no state");
  Check(SUNContext_Create(nullptr, &m.ctx), "SUNContext_Create");
  m.y = CheckPtr(N_VNew_Serial(n, m.ctx), "N_VNew_Serial");
  N_VConst(0.0, m.y);
  m.mem = CheckPtr(CVodeCreate(CV_BDF, m.ctx), "CVodeCreate");
  m.bw = (options.banded && system.half_bandwidth() >= 0 && system.half_bandwidth() < n - 1)
             ? system.half_bandwidth()
             : -1;
  if (m.bw >= 0) {
    m.a = CheckPtr(SUNBandMatrix(n, m.bw, m.bw, m.ctx), "SUNBandMatrix");
    m.ls = CheckPtr(SUNLinSol_Band(m.y, m.a, m.ctx), "SUNLinSol_Band");
  } else {
    m.a = CheckPtr(SUNDenseMatrix(n, n, m.ctx), "SUNDenseMatrix");
    m.ls = CheckPtr(SUNLinSol_Dense(m.y, m.a, m.ctx), "SUNLinSol_Dense");
  }
}

CvodeIntegrator::~CvodeIntegrator() = default;

void CvodeIntegrator::Reset(double t0, const double* y0) {
  auto& m = *impl_;
  const int n = m.sys.size();
  double* yp = N_VGetArrayPointer(m.y);
  for (int i = 0; i < n; ++i) yp[i] = y0[i];
  if (!m.initialized) {
    Check(CVodeInit(m.mem, &Impl::RhsFn, t0, m.y), "CVodeInit");
    Check(CVodeSetUserData(m.mem, &m), "CVodeSetUserData");
    Check(CVodeSetErrFile(m.mem, nullptr),
          "CVodeSetErrFile");  // failures are reported by exception
    Check(CVodeSStolerances(m.mem, m.opt.rtol, m.opt.atol), "CVodeSStolerances");
    Check(CVodeSetLinearSolver(m.mem, m.ls, m.a), "CVodeSetLinearSolver");
    if (m.sys.has_jacobian()) Check(CVodeSetJacFn(m.mem, &Impl::JacFn), "CVodeSetJacFn");
    Check(CVodeSetMaxNumSteps(m.mem, m.opt.max_steps), "CVodeSetMaxNumSteps");
    // Switching events (a grain jumping) need many step-size cuts from a quasi-static step.
    Check(CVodeSetMaxErrTestFails(m.mem, 30), "CVodeSetMaxErrTestFails");
    Check(CVodeSetMaxConvFails(m.mem, 30), "CVodeSetMaxConvFails");
    if (m.opt.max_step_s > 0) Check(CVodeSetMaxStep(m.mem, m.opt.max_step_s), "CVodeSetMaxStep");
    if (m.opt.max_order < 5) Check(CVodeSetMaxOrd(m.mem, m.opt.max_order), "CVodeSetMaxOrd");
    m.initialized = true;
  } else {
    Check(CVodeReInit(m.mem, t0, m.y), "CVodeReInit");
  }
}

void CvodeIntegrator::AdvanceTo(double t, double* y) {
  auto& m = *impl_;
  if (!m.initialized) throw std::logic_error("CvodeIntegrator::AdvanceTo before Reset");
  double tret = 0;
  Check(CVodeSetStopTime(m.mem, t), "CVodeSetStopTime");
  const int flag = CVode(m.mem, t, m.y, &tret, CV_NORMAL);
  if (flag < 0) {
    double tcur = tret;
    CVodeGetCurrentTime(m.mem, &tcur);
    std::ostringstream msg;
    msg << "CVODE: CVode failed at t = " << tcur << " s (target " << t << " s) with flag " << flag
        << " (" << FlagName(flag) << ")";
    throw std::runtime_error(msg.str());
  }
  const double* yp = N_VGetArrayPointer(m.y);
  for (int i = 0; i < m.sys.size(); ++i) y[i] = yp[i];
}

double CvodeIntegrator::time() const {
  double t = 0;
  if (impl_->initialized) CVodeGetCurrentTime(impl_->mem, &t);
  return t;
}

IntegratorStats CvodeIntegrator::stats() const {
  IntegratorStats s;
  if (!impl_->initialized) return s;
  void* mem = impl_->mem;
  long v = 0;
  CVodeGetNumSteps(mem, &v);
  s.steps = v;
  CVodeGetNumRhsEvals(mem, &v);
  s.rhs_evals = v;
  CVodeGetNumJacEvals(mem, &v);
  s.jac_evals = v;
  CVodeGetNumNonlinSolvIters(mem, &v);
  s.newton_iters = v;
  CVodeGetNumNonlinSolvConvFails(mem, &v);
  s.newton_fails = v;
  CVodeGetNumErrTestFails(mem, &v);
  s.error_fails = v;
  return s;
}

}  // namespace xmr::dynamics
