#include "xmrsim/scale/multipole_scale.h"

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "xmrsim/common/random.h"

namespace xmr::scale {
namespace {

void RequireAbove(const Eigen::Ref<const Points>& r, Eigen::Index k) {
  if (!(r(2, k) > 0.0)) {
    std::ostringstream m;
    m << "field point " << k << " at z = " << r(2, k)
      << " m is not above the scale surface (expected z > 0)";
    throw std::invalid_argument(m.str());
  }
}

double Sinc(double a) { return std::abs(a) < 1e-8 ? 1.0 - a * a / 6.0 : std::sin(a) / a; }

}  // namespace

Eigen::Vector3d FieldSource::FieldAt(const Eigen::Vector3d& r) const {
  Points h(3, 1);
  Field(r, h);
  return h.col(0);
}

bool MultipoleScaleOptions::IsValid(std::string* why) const {
  std::ostringstream m;
  if (!(pole_length_m > 0) || !std::isfinite(pole_length_m))
    m << "scale pole_length_m = " << pole_length_m << "; expected a finite length > 0";
  else if (!(thickness_m > 0) || !std::isfinite(thickness_m))
    m << "scale thickness_m = " << thickness_m << "; expected a finite thickness > 0";
  else if (!std::isfinite(remanence_T))
    m << "scale remanence_T = " << remanence_T << "; expected a finite value";
  else if (!(transition_width_m >= 0) || transition_width_m >= pole_length_m)
    m << "scale transition_width_m = " << transition_width_m << "; expected 0 <= w < pole length";
  else if (!std::isfinite(first_pole_centre_m))
    m << "scale first_pole_centre_m must be finite";
  else if (!(series_tolerance > 0) || series_tolerance >= 1)
    m << "series tolerance = " << series_tolerance << "; expected 0 < tol < 1";
  else if (max_harmonics < 1)
    m << "max harmonics = " << max_harmonics << "; expected >= 1";
  const std::string s = m.str();
  if (why) *why = s;
  return s.empty();
}

MultipoleSeries::MultipoleSeries(const MultipoleScaleOptions& o) : o_(o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
}

double MultipoleSeries::HarmonicAmplitude_T(int n, double z) const {
  const double k = n * kPi / o_.pole_length_m;
  const double thick = o_.soft_iron_backing ? 1.0 - std::exp(-2.0 * k * o_.thickness_m)
                                            : 1.0 - std::exp(-k * o_.thickness_m);
  return 2.0 * o_.remanence_T / (n * kPi) * thick * std::exp(-k * z) *
         Sinc(0.5 * k * o_.transition_width_m);
}

int MultipoleSeries::HarmonicsFor(double z) const {
  // Tail after n is below (2 Br / (n pi)) e^{-(n+2) k1 z} / (1 - e^{-2 k1 z}) (thickness and
  // transition factors are <= 1); stop when that is below tol * B_1(z).
  const double k1z = kPi * z / o_.pole_length_m;
  const double b1 = HarmonicAmplitude_T(1, z);
  const double geo = 1.0 - std::exp(-2.0 * k1z);
  int n = 1;
  while (n < o_.max_harmonics) {
    const double tail = 2.0 * std::abs(o_.remanence_T) / (n * kPi) * std::exp(-(n + 2) * k1z) / geo;
    if (tail <= o_.series_tolerance * std::abs(b1)) break;
    n += 2;
  }
  return n;
}

void MultipoleSeries::Field(const Eigen::Ref<const Points>& r, Eigen::Ref<Points> h) const {
  const double p = o_.pole_length_m, t = o_.thickness_m;
  const double k1 = kPi / p;
  const double t_eff = o_.soft_iron_backing ? 2.0 * t : t;
  for (Eigen::Index k = 0; k < r.cols(); ++k) {
    RequireAbove(r, k);
    const double z = r(2, k);
    const double th1 = k1 * (r(0, k) - o_.first_pole_centre_m);
    const int nmax = HarmonicsFor(z);
    // Recurrences over odd n: e^{i n th1}, e^{-n k1 z}, e^{-n k1 t_eff}.
    const std::complex<double> step = std::polar(1.0, 2.0 * th1);
    std::complex<double> ph = std::polar(1.0, th1);
    const double dz = std::exp(-2.0 * k1 * z), dt = std::exp(-2.0 * k1 * t_eff);
    double ez = std::exp(-k1 * z), et = std::exp(-k1 * t_eff);
    std::complex<double> sum = 0.0;
    double sign = 1.0;
    for (int n = 1; n <= nmax; n += 2) {
      const double kn = n * k1;
      const double amp = 2.0 * o_.remanence_T / (n * kPi) * (1.0 - et) * ez *
                         Sinc(0.5 * kn * o_.transition_width_m);
      sum += sign * amp * ph;
      ph *= step;
      ez *= dz;
      et *= dt;
      sign = -sign;
    }
    // Bz + i Bx = sum; H = B / mu0, no field across an infinitely wide scale.
    h(0, k) = sum.imag() / kMu0;
    h(1, k) = 0.0;
    h(2, k) = sum.real() / kMu0;
  }
}

PoleLayout MakePoleLayout(const MultipoleScaleOptions& o, int num_poles,
                          const ScaleImperfections& imp) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  if (num_poles < 1)
    throw std::invalid_argument("scale num_poles = " + std::to_string(num_poles) +
                                "; expected >= 1");
  if (!imp.pitch_profile_m.empty() &&
      imp.pitch_profile_m.size() != static_cast<size_t>(num_poles) + 1)
    throw std::invalid_argument(
        "scale pitch profile has " + std::to_string(imp.pitch_profile_m.size()) +
        " entries; expected num_poles + 1 = " + std::to_string(num_poles + 1));
  if (!(imp.pitch_sigma_m >= 0) || !(imp.magnetization_sigma >= 0))
    throw std::invalid_argument("scale pitch and magnetization sigmas must be >= 0");
  PoleLayout l;
  const double p = o.pole_length_m;
  // Pole j (of num_poles) is centred at x0 + (j - (P-1)/2) p; the middle pole (odd P) is +z at x0.
  const double first = o.first_pole_centre_m - 0.5 * (num_poles - 1) * p - 0.5 * p;
  const int mid = (num_poles - 1) / 2;
  std::mt19937_64 rng(imp.seed);
  auto gauss = [&rng] { return StandardNormal(rng); };
  for (int j = 0; j <= num_poles; ++j) {
    double b = first + j * p;
    if (imp.pitch_sigma_m > 0) b += imp.pitch_sigma_m * gauss();
    if (!imp.pitch_profile_m.empty()) b += imp.pitch_profile_m[j];
    l.boundaries_m.push_back(b);
  }
  for (int j = 0; j < num_poles; ++j) {
    const double sign = ((j - mid) % 2 == 0) ? 1.0 : -1.0;
    double m = 1.0;
    if (imp.magnetization_sigma > 0) m += imp.magnetization_sigma * gauss();
    l.magnetization.push_back(sign * m);
  }
  for (int j = 0; j < num_poles; ++j) {
    if (!(l.boundaries_m[j + 1] - l.boundaries_m[j] > o.transition_width_m)) {
      throw std::invalid_argument(
          "scale pole " + std::to_string(j) +
          " is shorter than the transition width after pitch errors; reduce the pitch sigma");
    }
  }
  return l;
}

std::vector<ChargeStrip> ChargeStrips(const MultipoleScaleOptions& o, const PoleLayout& l,
                                      int substrips) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  if (l.boundaries_m.size() != l.magnetization.size() + 1 || l.magnetization.empty())
    throw std::invalid_argument("pole layout: expected P >= 1 magnetizations and P + 1 boundaries");
  const double m0 = o.remanence_T / kMu0;  // [A/m]
  const double w = o.transition_width_m;
  const int ns = w > 0 ? std::max(1, substrips) : 0;
  // Magnetization profile along x as constant pieces (x1, x2, m).
  struct Piece {
    double x1, x2, m;
  };
  std::vector<Piece> pieces;
  const int np = l.num_poles();
  for (int j = 0; j < np; ++j) {
    const double a = l.boundaries_m[j] + (j > 0 ? 0.5 * w : 0.0);
    const double b = l.boundaries_m[j + 1] - (j + 1 < np ? 0.5 * w : 0.0);
    pieces.push_back({a, b, l.magnetization[j]});
    if (j + 1 < np && ns > 0) {  // linear transition to the next pole, midpoint steps
      const double c = l.boundaries_m[j + 1] - 0.5 * w;
      for (int s = 0; s < ns; ++s) {
        const double f = (s + 0.5) / ns;
        pieces.push_back({c + w * s / ns, c + w * (s + 1) / ns,
                          (1 - f) * l.magnetization[j] + f * l.magnetization[j + 1]});
      }
    }
  }
  std::vector<ChargeStrip> strips;
  for (const auto& pc : pieces) {
    const double sigma = pc.m * m0;  // top face charge M . n
    strips.push_back({pc.x1, pc.x2, 0.0, sigma});
    if (o.soft_iron_backing)
      strips.push_back({pc.x1, pc.x2, -2.0 * o.thickness_m, -sigma});  // image
    else
      strips.push_back({pc.x1, pc.x2, -o.thickness_m, -sigma});
  }
  return strips;
}

StripScale::StripScale(const MultipoleScaleOptions& o, PoleLayout layout, int substrips)
    : strips_(ChargeStrips(o, layout, substrips)) {}

void StripScale::Field(const Eigen::Ref<const Points>& r, Eigen::Ref<Points> h) const {
  for (Eigen::Index k = 0; k < r.cols(); ++k) {
    RequireAbove(r, k);
    const double x = r(0, k), z = r(2, k);
    double hx = 0, hz = 0;
    for (const auto& s : strips_) {
      const double hh = z - s.z0;
      const double a = (x - s.x1) / hh, b = (x - s.x2) / hh;
      // Hx = sigma/(4 pi) ln(((x-x1)^2 + h^2) / ((x-x2)^2 + h^2)),
      // Hz = sigma/(2 pi) (atan a - atan b), written as atan2 for accuracy far away.
      hx += s.sigma * std::log((a * a + 1.0) / (b * b + 1.0));
      hz += 2.0 * s.sigma * std::atan2(a - b, 1.0 + a * b);
    }
    h(0, k) = hx / (4.0 * kPi);
    h(1, k) = 0.0;
    h(2, k) = hz / (4.0 * kPi);
  }
}

}  // namespace xmr::scale
