#include "xmrsim/sensor/jiles_atherton.h"

#include <array>
#include <cmath>
#include <sstream>
#include <vector>

namespace xmr::sensor {
namespace {

constexpr double kMu0 = 4e-7 * 3.14159265358979323846;  // [T m/A]
// Quadrature levels (polar Gauss-Legendre x azimuthal trapezoid nodes), picked by the
// integrand's sharpness S = |He|/a + kappa: each agrees with a 400 x 256 reference to 1e-9 of Ms
// up to its S (measured over field angles and shares of S between field and anisotropy).
struct Level {
  int polar, azimuth;
  double max_sharpness;
};
constexpr Level kLevels[] = {{16, 16, 3}, {32, 24, 10}, {64, 48, 40}, {96, 64, HUGE_VAL}};

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n from Chebyshev guesses).
struct GaussLegendre {
  std::vector<double> t, w;
  explicit GaussLegendre(int n) : t(static_cast<size_t>(n)), w(static_cast<size_t>(n)) {
    for (int i = 0; i < n; ++i) {
      double x = std::cos(3.14159265358979323846 * (i + 0.75) / (n + 0.5)), dp = 1;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = x;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (x * p1 - p0) / (x * x - 1);
        const double dx = p1 / dp;
        x -= dx;
        if (std::abs(dx) < 1e-16) break;
      }
      t[static_cast<size_t>(i)] = x;
      w[static_cast<size_t>(i)] = 2 / ((1 - x * x) * dp * dp);
    }
  }
};

}  // namespace

bool JilesAthertonParams::IsValid(std::string* why) const {
  std::ostringstream m;
  if (!(ms_A_per_m > 0) || !std::isfinite(ms_A_per_m))
    m << "Jiles-Atherton Ms = " << ms_A_per_m << " A/m; expected > 0";
  else if (!(a_A_per_m > 0) || !std::isfinite(a_A_per_m))
    m << "Jiles-Atherton a = " << a_A_per_m << " A/m; expected > 0";
  else if (!(k_A_per_m > 0) || !std::isfinite(k_A_per_m))
    m << "Jiles-Atherton k = " << k_A_per_m << " A/m; expected > 0";
  else if (!(c >= 0 && c < 1))
    m << "Jiles-Atherton c = " << c << "; expected 0 <= c < 1";
  else if (!(alpha >= 0) || !std::isfinite(alpha))
    m << "Jiles-Atherton alpha = " << alpha << "; expected >= 0";
  else if (!(ku_J_per_m3 >= 0) || !std::isfinite(ku_J_per_m3) || ku_J_per_m3 > 1e7)
    m << "Jiles-Atherton Ku = " << ku_J_per_m3 << " J/m^3; expected 0 to 1e7";
  else if (!std::isfinite(easy_axis_deg))
    m << "Jiles-Atherton easy axis = " << easy_axis_deg << " deg; expected a finite angle";
  else if (ku_J_per_m3 / (kMu0 * ms_A_per_m * a_A_per_m) > 1000)
    m << "Jiles-Atherton Ku / (mu0 Ms a) = " << ku_J_per_m3 / (kMu0 * ms_A_per_m * a_A_per_m)
      << "; expected <= 1000 (the anhysteretic's quadrature resolves the moments' spread to "
         "there, to 1e-5 of Ms)";
  else if (!(3 * a_A_per_m > alpha * ms_A_per_m))
    m << "Jiles-Atherton 3a = " << 3 * a_A_per_m
      << " A/m is not above alpha Ms = " << alpha * ms_A_per_m
      << " A/m; expected 3a > alpha Ms (else the anhysteretic curve has no positive slope)";
  const std::string s = m.str();
  if (why) *why = s;
  return s.empty();
}

double Langevin(double x) {
  const double ax = std::abs(x);
  if (ax < 1e-3) return x / 3.0 - x * x * x / 45.0 + 2.0 * x * x * x * x * x / 945.0;
  if (ax > 20.0) return (x > 0 ? 1.0 : -1.0) - 1.0 / x;  // coth x = 1 to 1e-17
  return 1.0 / std::tanh(x) - 1.0 / x;
}

double LangevinDerivative(double x) {
  const double ax = std::abs(x);
  if (ax < 1e-3) return 1.0 / 3.0 - x * x / 15.0 + 2.0 * x * x * x * x / 189.0;
  if (ax > 20.0) return 1.0 / (x * x);  // 1/sinh^2 below 1e-16
  const double s = std::sinh(x);
  return 1.0 / (x * x) - 1.0 / (s * s);
}

double JilesAthertonSlope(const JilesAthertonParams& p, double h, double m, int delta) {
  const double he = h + p.alpha * m;
  const double man = p.ms_A_per_m * Langevin(he / p.a_A_per_m);
  const double dman = p.ms_A_per_m / p.a_A_per_m * LangevinDerivative(he / p.a_A_per_m);
  const double d = man - m;
  const double irr = d * delta > 0 ? d / (delta * p.k_A_per_m - p.alpha * d) : 0.0;
  return irr / (1 + p.c) + p.c / (1 + p.c) * dman;
}

void Anhysteretic(const JilesAthertonParams& p, const Eigen::Vector3d& he, Eigen::Vector3d* man_out,
                  Eigen::Matrix3d* jan_out) {
  Eigen::Vector3d& man = *man_out;
  Eigen::Matrix3d& jan = *jan_out;
  if (p.ku_J_per_m3 > 0) {
    // Polar angle from the easy axis u (t = cos), azimuth around it; the energy's maximum is
    // subtracted before exponentiating so that no weight overflows.
    const double psi = p.easy_axis_deg * 3.14159265358979323846 / 180.0;
    const Eigen::Vector3d u(std::cos(psi), std::sin(psi), 0), v(-std::sin(psi), std::cos(psi), 0),
        w(0, 0, 1);
    const Eigen::Vector3d h = he / p.a_A_per_m;
    const double hu = h.dot(u), hv = h.dot(v), hw = h.dot(w);
    const double kappa = p.ku_J_per_m3 / (kMu0 * p.ms_A_per_m * p.a_A_per_m);
    size_t lv = 0;
    while (h.norm() + kappa > kLevels[lv].max_sharpness) ++lv;
    static const std::vector<GaussLegendre> tables = [] {
      std::vector<GaussLegendre> g;
      for (const Level& l : kLevels) g.emplace_back(l.polar);
      return g;
    }();
    const GaussLegendre& gl = tables[lv];
    const int np = kLevels[lv].polar, na = kLevels[lv].azimuth;
    static thread_local std::vector<double> energy, cs, sn;
    energy.resize(static_cast<size_t>(np * na));
    cs.resize(static_cast<size_t>(na));
    sn.resize(static_cast<size_t>(na));
    for (int j = 0; j < na; ++j) {
      const double ph = 2 * 3.14159265358979323846 * j / na;
      cs[static_cast<size_t>(j)] = std::cos(ph);
      sn[static_cast<size_t>(j)] = std::sin(ph);
    }
    // A field in the film plane (hw = 0, the encoder's case) makes the integrand even in the
    // azimuth: half the nodes, the others counted twice, the odd moments zero.
    const bool in_plane = hw == 0;
    const int nj = in_plane ? na / 2 + 1 : na;
    double emax = -HUGE_VAL;
    for (int i = 0; i < np; ++i) {
      const double t = gl.t[static_cast<size_t>(i)], s = std::sqrt(1 - t * t);
      for (int j = 0; j < nj; ++j) {
        const double e = hu * t +
                         s * (hv * cs[static_cast<size_t>(j)] + hw * sn[static_cast<size_t>(j)]) +
                         kappa * t * t;
        energy[static_cast<size_t>(i * na + j)] = e;
        emax = std::max(emax, e);
      }
    }
    double z = 0;
    Eigen::Vector3d s1 = Eigen::Vector3d::Zero();
    Eigen::Matrix3d s2 = Eigen::Matrix3d::Zero();
    for (int i = 0; i < np; ++i) {
      const double t = gl.t[static_cast<size_t>(i)], s = std::sqrt(1 - t * t);
      for (int j = 0; j < nj; ++j) {
        const double fold = in_plane && j > 0 && j < na / 2 ? 2.0 : 1.0;
        const double wt = fold * gl.w[static_cast<size_t>(i)] *
                          std::exp(energy[static_cast<size_t>(i * na + j)] - emax);
        // The moment in the (u, v, w) frame; rotated to the film's frame below.
        const Eigen::Vector3d mf(t, s * cs[static_cast<size_t>(j)], s * sn[static_cast<size_t>(j)]);
        z += wt;
        s1 += wt * mf;
        s2 += wt * mf * mf.transpose();
      }
    }
    if (in_plane) {
      s1.z() = 0;
      s2(0, 2) = s2(2, 0) = s2(1, 2) = s2(2, 1) = 0;
    }
    Eigen::Matrix3d r;
    r.col(0) = u;
    r.col(1) = v;
    r.col(2) = w;
    const Eigen::Vector3d mean = s1 / z;
    const Eigen::Matrix3d cov = s2 / z - mean * mean.transpose();
    man = p.ms_A_per_m * (r * mean);
    jan = p.ms_A_per_m / p.a_A_per_m * (r * cov * r.transpose());
    return;
  }
  const double hn = he.norm();
  const double x = hn / p.a_A_per_m;
  man = Eigen::Vector3d::Zero();
  if (hn > 0) {
    const Eigen::Vector3d e = he / hn;
    man = p.ms_A_per_m * Langevin(x) * e;
    // J_an = Ms [L'(x)/a e e^T + L(x)/|He| (I - e e^T)]; L(x)/|He| -> 1/(3a) as He -> 0.
    const double perp = x < 1e-3 ? (1.0 / 3.0 - x * x / 45.0) / p.a_A_per_m : Langevin(x) / hn;
    jan = p.ms_A_per_m * (LangevinDerivative(x) / p.a_A_per_m * e * e.transpose() +
                          perp * (Eigen::Matrix3d::Identity() - e * e.transpose()));
  } else {
    jan = p.ms_A_per_m / (3 * p.a_A_per_m) * Eigen::Matrix3d::Identity();
  }
}

bool JilesAthertonRate(const JilesAthertonParams& p, const Eigen::Vector3d& h,
                       const Eigen::Vector3d& m, const Eigen::Vector3d& dhdt,
                       Eigen::Vector3d* dmdt) {
  const Eigen::Vector3d he = h + p.alpha * m;
  Eigen::Vector3d man;
  Eigen::Matrix3d jan;
  Anhysteretic(p, he, &man, &jan);
  const Eigen::Vector3d d = man - m;
  const double dn = d.norm();
  Eigen::Vector3d irr = Eigen::Vector3d::Zero();
  if (dn > 0) {
    const double drive = d.dot(dhdt) / dn;
    if (drive > 0) {
      const double den = p.k_A_per_m - p.alpha * dn;
      if (!(den > 0)) return false;
      irr = d * drive / den;
    }
  }
  *dmdt = irr / (1 + p.c) + p.c / (1 + p.c) * (jan * dhdt);
  return dmdt->allFinite();
}

}  // namespace xmr::sensor
