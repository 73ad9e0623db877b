#include "xmrsim/sensor/stoner_wohlfarth.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "xmrsim/common/constants.h"
#include "xmrsim/common/parallel.h"
#include "xmrsim/common/random.h"
#include "xmrsim/sensor/demag.h"

namespace xmr::sensor {
namespace {

// Inverse of the standard normal CDF (Acklam's rational approximation, |rel. error| < 1.2e-9).
double NormalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - 0.02425) return -NormalQuantile(1 - p);
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

}  // namespace

bool FilmOptions::IsValid(std::string* why) const {
  std::ostringstream m;
  if (grains < 1)
    m << "film grains K = " << grains << "; expected K >= 1";
  else if (!(hk_median_A_per_m >= 0) || !std::isfinite(hk_median_A_per_m))
    m << "film hk_median_A_per_m = " << hk_median_A_per_m << "; expected a finite H_K >= 0";
  else if (!(hk_sigma >= 0) || !std::isfinite(hk_sigma))
    m << "film hk_sigma = " << hk_sigma << "; expected >= 0";
  else if (!(easy_axis_sigma_deg >= 0) || !std::isfinite(easy_axis_mean_deg))
    m << "film easy-axis spread must be >= 0 and the mean finite";
  else if (!(ms_A_per_m > 0) || !std::isfinite(ms_A_per_m))
    m << "film ms_A_per_m = " << ms_A_per_m << "; expected > 0";
  else if (!(length_m > 0) || !(width_m > 0) || !(thickness_m > 0))
    m << "film length, width and thickness must be > 0 m";
  else if (!(damping > 0) || !std::isfinite(damping))
    m << "film damping alpha = " << damping << "; expected alpha > 0";
  else if (!std::isfinite(coupling_A_per_m))
    m << "film coupling must be finite";
  else if (ensemble == Ensemble::kEdgeQuadrature &&
           (edge_nodes < 1 || hk_nodes < 1 || axis_nodes < 1 || end_nodes < 1 ||
            static_cast<double>(edge_nodes) *
                    (static_cast<double>(hk_nodes) * axis_nodes + end_nodes) >
                1e6))
    m << "film quadrature nodes " << edge_nodes << " x (" << hk_nodes << " x " << axis_nodes
      << " + " << end_nodes << " end nodes); expected >= 1 each and at most 10^6 in all";
  else if (ensemble == Ensemble::kEdgeQuadrature && ends != StripEnds::kIgnored &&
           !(length_m >= width_m))
    m << "film length " << length_m * 1e6 << " um < width " << width_m * 1e6
      << " um with square or rounded ends; expected length >= width (the strip runs along x)";
  else if (!std::isfinite(ends_tangent_offset_rad))
    m << "film ends' tangent offset must be finite";
  else if (ensemble == Ensemble::kEdgeQuadrature && edge_part == EdgePart::kEnds &&
           ends == StripEnds::kIgnored)
    m << "film edge part: the ends of a strip whose ends are ignored; expected square or "
         "rounded ends";
  else if (!(array_gap_m >= 0) || !std::isfinite(array_gap_m))
    m << "film array_gap_um = " << array_gap_m * 1e6 << "; expected a finite gap >= 0 (0 = an "
      << "isolated strip)";
  else if (array_gap_m > 0 && ensemble != Ensemble::kEdgeQuadrature)
    m << "film array_gap_um = " << array_gap_m * 1e6
      << " with drawn grains; expected 0 (the neighbouring strips' fields are the edge "
         "quadrature's; set film.ensemble: edge_quadrature)";
  else if (!(wall_propagation_A_per_m >= 0) || !std::isfinite(wall_propagation_A_per_m))
    m << "film wall_propagation_mT = " << wall_propagation_A_per_m * kMu0 * 1e3
      << "; expected a finite propagation field >= 0 (0 = no wall motion)";
  else if (wall_propagation_A_per_m > 0 && coupling_A_per_m != 0)
    m << "film wall_propagation_mT = " << wall_propagation_A_per_m * kMu0 * 1e3
      << " with coupling_mT = " << coupling_A_per_m * kMu0 * 1e3
      << "; expected one of them 0 (wall motion is applied to uncoupled grains)";
  else if (ensemble == Ensemble::kEdgeQuadrature && hard_fraction > 0)
    m << "film hard_fraction = " << hard_fraction
      << " with the edge quadrature; expected 0 (the strip's edges are the hard part)";
  else if (demag_factors &&
           (!(demag_factors->minCoeff() >= 0) ||
            (std::abs(demag_factors->sum() - 1) > 1e-9 && demag_factors->sum() != 0)))
    m << "film demag factors must be >= 0 and sum to 1 (or all 0)";
  const std::string s = m.str();
  if (why) *why = s;
  return s.empty();
}

double StripTransverseDemag(double y, double w, double t, double gap) {
  const double own = (std::atan(t / (2 * y)) + std::atan(t / (2 * (w - y)))) / kPi;
  if (!(gap > 0)) return own;
  const double p = w + gap;
  // The nearest neighbours' facing edges (a gap beyond each of ours) carry the opposite charge.
  const double near = (std::atan(t / (2 * (y + gap))) + std::atan(t / (2 * (w - y + gap)))) / kPi;
  // Every face in the thin limit, less the four taken exactly.
  const double thin_all =
      t / (2 * p) * (1 / std::tan(kPi * y / p) + 1 / std::tan(kPi * (w - y) / p));
  const double thin_taken =
      t / (2 * kPi) * (1 / y + 1 / (w - y) - 1 / (y + gap) - 1 / (w - y + gap));
  return own - near + (thin_all - thin_taken);
}

namespace {

// The edge-domain quadrature (FilmOptions::Ensemble::kEdgeQuadrature).
std::vector<SwGrain> EdgeQuadrature(const FilmOptions& o, double film_hs) {
  const double w = o.width_m, t = o.thickness_m, half = 0.5 * w;
  // The side cells see the array's field; an end's cells their own edge's (the neighbours'
  // sides run past the ends, not across them).
  auto local_n = [&](double ye) { return StripTransverseDemag(ye, w, t, o.array_gap_m); };
  auto end_n = [&](double ye) { return StripTransverseDemag(ye, w, t, 0.0); };
  struct Node {
    double n, side, end, n_end;  // local N; the film's share nearest a side edge and an end;
                                 // the end cells' local N
  };
  // The length of the line at distance y from the edge that is nearest to a side (c0 - c1 y)
  // and to an end (e0 - e1 y), over the strip's area (StripEnds).
  const double l = o.length_m;
  double c0 = 2 * l, c1 = 0, e0 = 0, e1 = 0, area = l * w;
  if (o.ends == StripEnds::kSquare) {
    c1 = 4, e0 = 2 * w, e1 = 4;
  } else if (o.ends == StripEnds::kRounded) {
    c0 = 2 * (l - w), e0 = kPi * w, e1 = 2 * kPi, area = (l - w) * w + 0.25 * kPi * w * w;
  }
  // The outline's line lengths integrated over [a, b], as shares of the area. For kIgnored this
  // is (b - a) / half, the uniform share of a long strip.
  auto share = [&](double a, double b, double k0, double k1) {
    if (o.ends == StripEnds::kIgnored) return k0 > 0 ? (b - a) / half : 0.0;
    return (k0 * (b - a) - 0.5 * k1 * (b * b - a * a)) / area;
  };
  std::vector<Node> across;
  // Cells [a, b] of distance from the edge, each one node at its geometric centre.
  auto add_cells = [&](double a, double b, int cells) {
    if (!(b > a) || cells < 1) return;
    const double l0 = std::log(a), dl = (std::log(b) - l0) / cells;
    for (int j = 0; j < cells; ++j) {
      const double ca = std::exp(l0 + j * dl), cb = std::exp(l0 + (j + 1) * dl);
      const double yc = std::sqrt(ca * cb);
      across.push_back({local_n(yc), share(ca, cb, c0, c1), share(ca, cb, e0, e1), end_n(yc)});
    }
  };
  const double y0 = std::min(t / 20, 0.5 * half);
  // The outermost t/20: one node.
  across.push_back(
      {local_n(0.5 * y0), share(0, y0, c0, c1), share(0, y0, e0, e1), end_n(0.5 * y0)});
  if (o.window_hi_A_per_m > 0 && o.window_lo_A_per_m > 0) {
    // The distance from the edge where the local field is H_s (N decreases away from the edge).
    auto at_field = [&](double hs) {
      const double n = hs / o.ms_A_per_m;
      if (n >= local_n(y0)) return y0;
      if (n <= local_n(half)) return half;
      double lo = y0, hi = half;
      for (int it = 0; it < 200; ++it) {
        const double mid = std::sqrt(lo * hi);
        (local_n(mid) > n ? lo : hi) = mid;
      }
      return std::sqrt(lo * hi);
    };
    const double ya = at_field(o.window_hi_A_per_m), yb = at_field(o.window_lo_A_per_m);
    if (o.wall_propagation_A_per_m > 0) {
      // With wall motion the cells pinned above the window are hysteretic too: a wall reverses
      // them each half turn, all of one tangent at nearly one field angle. They take the
      // window's node density, so that the distance nodes' staggered tangents smooth their
      // reversals (4 nodes there left the rim's tangents to converge alone).
      add_cells(y0, yb, std::max(1, o.edge_nodes - 5));
    } else {
      add_cells(y0, ya, 4);
      add_cells(ya, yb, std::max(1, o.edge_nodes - 9));
    }
    add_cells(yb, half, 4);
  } else {
    add_cells(y0, half, std::max(1, o.edge_nodes - 1));
  }
  // An end cell's anisotropies in one: the intrinsic H_K along psi, the local shape field
  // Ms N easy along the edge's tangent phi, less the film's H_s along x that the solver adds to
  // every grain. Uniaxial terms add as (H e^{2 i axis}), so the sum is one uniaxial anisotropy.
  auto end_grain = [&](double hk, double psi, double n, double phi, double weight) {
    const double re = hk * std::cos(2 * psi) + o.ms_A_per_m * n * std::cos(2 * phi) - film_hs;
    const double im = hk * std::sin(2 * psi) + o.ms_A_per_m * n * std::sin(2 * phi);
    return SwGrain{std::hypot(re, im), 0.5 * std::atan2(im, re), weight, 0.0};
  };
  // The film's order: runs of one H_K and axis stratum (sides) or one tangent (rounded ends),
  // the distance from the edge innermost. Neighbouring grains share the solver's SIMD blocks,
  // and a block iterates until its slowest lane has settled; along a run the cells switch at
  // neighbouring field angles, so a block's jumps come together (node-major order cost
  // tmr_default 14% and amr_edge_strip 6% more time; the moments' sums change only in rounding).
  const bool sides = o.edge_part != EdgePart::kEnds, ends = o.edge_part != EdgePart::kSides;
  std::vector<std::vector<SwGrain>> runs;
  auto run_of = [&](size_t k) -> std::vector<SwGrain>& {
    if (runs.size() <= k) runs.resize(k + 1);
    return runs[k];
  };
  auto hk_at = [&](int i) {
    const double z = o.hk_nodes == 1 ? 0.0 : NormalQuantile((i + 0.5) / o.hk_nodes);
    return o.hk_median_A_per_m * std::exp(o.hk_sigma * z);
  };
  for (size_t j = 0; j < across.size(); ++j) {
    const Node& node = across[j];
    for (int i = 0; i < o.hk_nodes; ++i) {
      const double hk = hk_at(i);
      for (int a = 0; a < o.axis_nodes; ++a) {
        const double za = o.axis_nodes == 1 ? 0.0 : NormalQuantile((a + 0.5) / o.axis_nodes);
        const double psi = (o.easy_axis_mean_deg + o.easy_axis_sigma_deg * za) * kPi / 180.0;
        const double wa = 1.0 / (o.hk_nodes * o.axis_nodes);
        // The grain's shape field is the local one; the film's H_s is its average.
        const size_t key = static_cast<size_t>(2 * (i * o.axis_nodes + a));
        if (node.side > 0 && sides)
          run_of(key).push_back({hk, psi, node.side * wa, o.ms_A_per_m * node.n - film_hs});
        if (node.end > 0 && ends && o.ends == StripEnds::kSquare)  // the end faces: easy along y
          run_of(key + 1).push_back(end_grain(hk, psi, node.n_end, 0.5 * kPi, node.end * wa));
      }
    }
    if (node.end > 0 && ends && o.ends == StripEnds::kRounded) {
      // A rounded end's tangents, staggered from one distance node to the next by a
      // golden-ratio sequence, so that neighbouring cells switch at other field angles. The
      // tangents spread the axes far wider than the intrinsic dispersion, and near the edge
      // the local shape field outweighs H_K: each tangent takes one H_K stratum, in turn
      // (shifted by one from node to node), instead of the product of both.
      const double stagger = std::fmod(0.5 + 0.6180339887498949 * static_cast<double>(j), 1.0);
      const double psi = o.easy_axis_mean_deg * kPi / 180.0;
      for (int e = 0; e < o.end_nodes; ++e)
        run_of(static_cast<size_t>(2 * o.hk_nodes * o.axis_nodes + e))
            .push_back(end_grain(hk_at(static_cast<int>((j + e) % o.hk_nodes)), psi, node.n_end,
                                 kPi * (e + stagger) / o.end_nodes + o.ends_tangent_offset_rad,
                                 node.end / o.end_nodes));
    }
  }
  std::vector<SwGrain> grains;
  for (const auto& r : runs) grains.insert(grains.end(), r.begin(), r.end());
  if (grains.empty())
    throw std::invalid_argument(
        "edge quadrature: the film holds no cells (only the ends of a strip with ignored ends?)");
  return grains;
}

}  // namespace

SwFilm::SwFilm(const FilmOptions& o) : o_(o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  if (o.ensemble == Ensemble::kEdgeQuadrature) {
    Init();
    grains_ = EdgeQuadrature(o, hs_);
    return;
  }
  std::mt19937_64 rng(o.seed);
  const double w = 1.0 / o.grains;
  // Stratified isotropic axes follow a golden-ratio sequence from a seeded start, so that any
  // run of neighbouring H_K quantiles (the hard tail) still covers all directions evenly.
  const double u0 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  for (int i = 0; i < o.grains; ++i) {
    const double z = o.stratified ? NormalQuantile((i + 0.5) / o.grains) : StandardNormal(rng);
    const double hk = o.hk_median_A_per_m * std::exp(o.hk_sigma * z);
    double psi;
    if (o.easy_axis == EasyAxisDistribution::kIsotropic) {
      // Uniaxial: [0, pi) covers every direction.
      const double u = o.stratified ? std::fmod(u0 + 0.6180339887498949 * i, 1.0)
                                    : static_cast<double>(rng() >> 11) * 0x1.0p-53;
      psi = kPi * u;
    } else {
      psi = (o.easy_axis_mean_deg + o.easy_axis_sigma_deg * StandardNormal(rng)) * kPi / 180.0;
    }
    grains_.push_back({hk, psi, w * (1.0 - o.hard_fraction)});
  }
  if (o.hard_fraction > 0) {
    const double v0 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    // Strata [p0, p1) of the lognormal's probability, each with its share of the grains, at
    // equal-probability quantiles inside it.
    struct Stratum {
      double p0, p1;
      int grains;
    };
    std::vector<Stratum> strata{{0.0, 1.0, o.hard_grains}};
    if (o.hard_window && o.window_hi_A_per_m > 0 && o.window_lo_A_per_m > 0 &&
        o.hard_hk_sigma > 0 && o.hard_grains >= 16) {
      auto cdf = [&](double hk) {
        return 0.5 * std::erfc(-std::log(hk / o.hard_hk_median_A_per_m) /
                               (o.hard_hk_sigma * std::sqrt(2.0)));
      };
      const double pa = cdf(o.window_lo_A_per_m), pb = cdf(o.window_hi_A_per_m);
      const int side = o.hard_grains / 8;
      // A window of (numerically) no probability keeps the whole lognormal's strata.
      if (pb - pa > 1e-9)
        strata = {{0.0, pa, side}, {pa, pb, o.hard_grains - 2 * side}, {pb, 1.0, side}};
    }
    int i = 0;
    for (const Stratum& st : strata) {
      if (!(st.p1 > st.p0)) continue;
      const double wh = o.hard_fraction * (st.p1 - st.p0) / st.grains;
      for (int k = 0; k < st.grains; ++k, ++i) {
        // Kept inside (0, 1) where a stratum ends at a rounded-off tail.
        const double p =
            std::clamp(st.p0 + (st.p1 - st.p0) * (k + 0.5) / st.grains, 1e-300, 1 - 0x1.0p-53);
        const double hk = o.hard_hk_median_A_per_m * std::exp(o.hard_hk_sigma * NormalQuantile(p));
        // Golden-ratio axes: every H_K quantile range covers all directions evenly.
        grains_.push_back({hk, kPi * std::fmod(v0 + 0.6180339887498949 * i, 1.0), wh});
      }
    }
  }
  Init();
}

SwFilm::SwFilm(const FilmOptions& o, std::vector<SwGrain> grains)
    : o_(o), grains_(std::move(grains)) {
  o_.grains = static_cast<int>(grains_.size());
  std::string why;
  if (!o_.IsValid(&why)) throw std::invalid_argument(why);
  double sum = 0;
  for (size_t i = 0; i < grains_.size(); ++i) {
    const auto& g = grains_[i];
    if (!(g.hk_A_per_m >= 0) || !std::isfinite(g.hk_A_per_m))
      throw std::invalid_argument("grain " + std::to_string(i) +
                                  ": H_K = " + std::to_string(g.hk_A_per_m) +
                                  " A/m; expected a finite H_K >= 0");
    if (!(g.weight > 0) || !std::isfinite(g.easy_axis_rad))
      throw std::invalid_argument("grain " + std::to_string(i) +
                                  ": weight must be > 0 and the easy axis finite");
    sum += g.weight;
  }
  for (auto& g : grains_) g.weight /= sum;
  Init();
}

void SwFilm::Init() {
  n_ = o_.demag_factors ? *o_.demag_factors
                        : PrismDemagFactors(o_.length_m, o_.width_m, o_.thickness_m);
  hs_ = o_.ms_A_per_m * (n_.y() - n_.x());
}

double SwFilm::Energy(int i, double th, const Eigen::Vector2d& h) const {
  const auto& g = grains_[i];
  const double a = std::sin(th - g.easy_axis_rad), s = std::sin(th);
  return 0.5 * g.hk_A_per_m * a * a + 0.5 * (hs_ + g.shape_A_per_m) * s * s -
         (h.x() * std::cos(th) + h.y() * std::sin(th));
}

double SwFilm::Torque(int i, double th, const Eigen::Vector2d& h) const {
  const auto& g = grains_[i];
  return 0.5 * g.hk_A_per_m * std::sin(2 * (th - g.easy_axis_rad)) +
         0.5 * (hs_ + g.shape_A_per_m) * std::sin(2 * th) +
         (h.x() * std::sin(th) - h.y() * std::cos(th));
}

double SwFilm::Stiffness(int i, double th, const Eigen::Vector2d& h) const {
  const auto& g = grains_[i];
  return g.hk_A_per_m * std::cos(2 * (th - g.easy_axis_rad)) +
         (hs_ + g.shape_A_per_m) * std::cos(2 * th) + (h.x() * std::cos(th) + h.y() * std::sin(th));
}

double SwFilm::Anisotropy(int i, Eigen::Vector2d* axis) const {
  const auto& g = grains_[i];
  const double a = g.hk_A_per_m * std::cos(2 * g.easy_axis_rad) + hs_ + g.shape_A_per_m,
               b = g.hk_A_per_m * std::sin(2 * g.easy_axis_rad);
  const double psi = a == 0 && b == 0 ? 0.0 : 0.5 * std::atan2(b, a);
  *axis = {std::cos(psi), std::sin(psi)};
  return std::hypot(a, b);
}

namespace {
// Kondorsky's rule on one grain at (c, s) = (cos theta, sin theta) in field h, with its
// anisotropy H_eff along u: true when the field along u opposes the grain's side of the axis by
// more than hp and the grain has a second well to be swept into (h inside its astroid,
// |h.u|^(2/3) + |h x u|^(2/3) < H_eff^(2/3)).
bool WallTriggered(const Eigen::Vector2d& u, double heff, double hp, double c, double s,
                   const Eigen::Vector2d& h) {
  const double mu = c * u.x() + s * u.y();
  if (mu == 0 || !(heff > 0)) return false;
  const double hu = h.x() * u.x() + h.y() * u.y();
  if (!((mu > 0 ? hu : -hu) < -hp)) return false;
  const double hv = h.y() * u.x() - h.x() * u.y();
  return std::cbrt(hu * hu) + std::cbrt(hv * hv) < std::cbrt(heff * heff);
}

// Where a released grain starts: the opposite direction, turned the way the field pulls (so
// that the unwrapped angle follows the field's sense of rotation).
double ReleaseStart(double c, double s, double theta, const Eigen::Vector2d& h) {
  return theta + (c * h.y() - s * h.x() >= 0 ? kPi : -kPi);
}
}  // namespace

double AstroidSwitchingField(double psi) {
  const double c = std::pow(std::abs(std::cos(psi)), 2.0 / 3.0),
               s = std::pow(std::abs(std::sin(psi)), 2.0 / 3.0);
  return std::pow(c + s, -1.5);
}

double FollowMinimum(const SwFilm& film, int i, double th, const Eigen::Vector2d& h, bool* jumped,
                     bool long_steps) {
  // Descent that never climbs: Newton inside a convex basin, bounded downhill steps elsewhere.
  // Leaving the start's convex region means its minimum vanished: an irreversible jump. Steps are
  // bounded by kFollowStep_rad, well below the landscape's features, and by kJumpStep_rad once
  // the grain has jumped (sw_relax.h).
  bool left_basin = false;
  const double th0 = th;
  double e = film.Energy(i, th, h);
  for (int it = 0; it < 2000; ++it) {
    const double g = film.Torque(i, th, h);
    const double c = film.Stiffness(i, th, h);
    if (!(c > 0)) left_basin = true;
    const bool far = long_steps && left_basin && std::abs(th - th0) > kJumpMoved_rad;
    const double cap = far ? kJumpStep_rad : kFollowStep_rad;
    double step;
    if (c > 0) {
      step = -g / c;
      if (std::abs(step) > cap) step = step > 0 ? cap : -cap;
    } else {
      step = g > 0 ? -cap : (g < 0 ? cap : cap);  // at a maximum: either way down
    }
    double th_new = th + step, e_new = film.Energy(i, th_new, h);
    // Backtrack only on real steps: near the minimum the energy is flat to rounding (a
    // sqrt(eps) ~ 1e-8 rad limit), while Newton converges there quadratically. A jumping grain's
    // long downhill step is halved down to the short one.
    for (int k = 0;
         k < 40 && e_new > e && (c > 0 ? std::abs(step) > 1e-6 : std::abs(step) > kFollowStep_rad);
         ++k) {
      step *= 0.5;
      th_new = th + step;
      e_new = film.Energy(i, th_new, h);
    }
    th = th_new;
    e = e_new;
    if (c > 0 && std::abs(step) < 1e-14) break;
  }
  // A jump also moves the grain: a minimum that merely shifted past a concave patch does not.
  if (jumped) *jumped = left_basin && std::abs(th - th0) > kJumpMoved_rad;
  return th;
}

QuasiStaticSolver::QuasiStaticSolver(const SwFilm& film, SimdLevel level)
    : film_(film), level_(SupportedSimd(level)) {
  const size_t n = static_cast<size_t>(film.size()), padded = (n + 15) / 16 * 16;
  g_.n = n;
  g_.hk.assign(padded, 0.0);
  g_.cpsi.assign(padded, 1.0);
  g_.spsi.assign(padded, 0.0);
  g_.weight.assign(padded, 0.0);
  g_.shape.assign(padded, 0.0);
  for (size_t i = 0; i < n; ++i) {
    const SwGrain& gr = film.grains()[i];
    g_.hk[i] = gr.hk_A_per_m;
    g_.cpsi[i] = std::cos(gr.easy_axis_rad);
    g_.spsi[i] = std::sin(gr.easy_axis_rad);
    g_.weight[i] = gr.weight;
    g_.shape[i] = gr.shape_A_per_m;
    if (film.options().wall_propagation_A_per_m > 0) {
      Eigen::Vector2d u;
      heff_.push_back(film.Anisotropy(static_cast<int>(i), &u));
      ux_.push_back(u.x());
      uy_.push_back(u.y());
    }
  }
  Reset(0.0);
}

void QuasiStaticSolver::Reset(double theta0) {
  const size_t padded = g_.hk.size();
  st_.c.assign(padded, std::cos(theta0));
  st_.s.assign(padded, std::sin(theta0));
  st_.theta.assign(padded, theta0);
  hist_.d1.assign(padded, 0.0);
  hist_.d2.assign(padded, 0.0);
}

void QuasiStaticSolver::Reset(std::vector<double> theta) {
  if (theta.size() != g_.n)
    throw std::invalid_argument("quasi-static reset: one angle per grain expected");
  Reset(0.0);
  for (size_t i = 0; i < g_.n; ++i) {
    st_.c[i] = std::cos(theta[i]);
    st_.s[i] = std::sin(theta[i]);
    st_.theta[i] = theta[i];
  }
}

std::vector<double> QuasiStaticSolver::theta() const {
  return std::vector<double>(st_.theta.begin(), st_.theta.begin() + g_.n);
}

FilmMoments QuasiStaticSolver::BlockMoments(size_t b) const {
  FilmMoments m;
  const size_t end = std::min(g_.n, (b + 1) * kMomentBlock);
  for (size_t i = b * kMomentBlock; i < end; ++i) {
    const double w = g_.weight[i], c = st_.c[i], s = st_.s[i];
    m.mx += w * c;
    m.my += w * s;
    m.mxx += w * (c * c);
    m.mxy += w * (c * s);
    m.myy += w * (s * s);
  }
  return m;
}

FilmMoments QuasiStaticSolver::Moments() const {
  FilmMoments m;
  const size_t blocks = (g_.n + kMomentBlock - 1) / kMomentBlock;
  for (size_t b = 0; b < blocks; ++b) m += BlockMoments(b);
  return m;
}

Eigen::Vector2d QuasiStaticSolver::MeanM() const {
  const FilmMoments m = Moments();
  return {m.mx, m.my};
}

int QuasiStaticSolver::SweepWalls(const Eigen::Vector2d& h, size_t begin, size_t end) {
  const double hp = film_.options().wall_propagation_A_per_m;
  if (!(hp > 0)) return 0;
  int swept = 0;
  end = std::min(end, g_.n);
  // Triggered grains start from the opposite direction and their 16-lane block relaxes again
  // (the others, already at rest, take one converged Newton step); a grain that came back to
  // its side had no second well after all and keeps its state.
  constexpr size_t kLanes = 16;
  for (size_t b = begin; b < end; b += kLanes) {
    size_t idx[kLanes];
    double c0[kLanes], s0[kLanes], t0[kLanes];
    size_t k = 0;
    for (size_t i = b; i < std::min(end, b + kLanes); ++i) {
      const Eigen::Vector2d u(ux_[i], uy_[i]);
      if (!WallTriggered(u, heff_[i], hp, st_.c[i], st_.s[i], h)) continue;
      idx[k] = i;
      c0[k] = st_.c[i];
      s0[k] = st_.s[i];
      t0[k] = st_.theta[i];
      ++k;
      st_.theta[i] = ReleaseStart(st_.c[i], st_.s[i], st_.theta[i], h);
      st_.c[i] = -st_.c[i];
      st_.s[i] = -st_.s[i];
    }
    if (k == 0) continue;
    RelaxGrains(g_, film_.shape_field_A_per_m(), h.x(), h.y(), st_, st_, b,
                std::min(end, b + kLanes), level_, /*long_steps=*/false);
    for (size_t q = 0; q < k; ++q) {
      const size_t i = idx[q];
      const double before = c0[q] * ux_[i] + s0[q] * uy_[i],
                   after = st_.c[i] * ux_[i] + st_.s[i] * uy_[i];
      if (before * after < 0) {
        ++swept;
        continue;
      }
      st_.c[i] = c0[q];
      st_.s[i] = s0[q];
      st_.theta[i] = t0[q];
    }
  }
  return swept;
}

int QuasiStaticSolver::Step(const Eigen::Vector2d& h) {
  const double j = film_.options().coupling_A_per_m, hs = film_.shape_field_A_per_m();
  if (j == 0)
    return RelaxGrains(g_, hs, h.x(), h.y(), st_, st_, 0, g_.n, level_, true,
                       predict_ ? &hist_ : nullptr) +
           SweepWalls(h, 0, g_.n);
  start_ = st_;
  int jumps = 0;
  Eigen::Vector2d mean = MeanM();
  // Mean-field coupling: iterate the grains against the ensemble mean to a fixed point.
  for (int iter = 0; iter < 100; ++iter) {
    const Eigen::Vector2d hi = h + j * mean;
    jumps = RelaxGrains(g_, hs, hi.x(), hi.y(), start_, st_, 0, g_.n, level_);
    const Eigen::Vector2d next = MeanM();
    if ((next - mean).norm() < 1e-13) break;
    mean = next;
  }
  return jumps;
}

int QuasiStaticSolver::Run(const Eigen::Vector2d* h, size_t n, FilmMoments* out, int threads) {
  const size_t blocks = (g_.n + kMomentBlock - 1) / kMomentBlock;
  // Threads pay off over a run of fields, not per field: a short run (a single Step of the
  // streaming encoder) stays on the calling thread. Both paths give the same bits.
  constexpr size_t kMinParallelFields = 64;
  if (film_.options().coupling_A_per_m != 0 || threads <= 1 || blocks <= 1 ||
      n < kMinParallelFields) {
    int jumps = 0;
    for (size_t k = 0; k < n; ++k) {
      jumps += Step(h[k]);
      out[k] = Moments();
    }
    return jumps;
  }
  // Grains are independent without coupling: each block runs through all n fields on its own.
  const double hs = film_.shape_field_A_per_m();
  std::vector<FilmMoments> partial(blocks * n);
  std::vector<int> jumps(blocks, 0);
  ParallelFor(blocks, threads, [&](size_t b0, size_t b1) {
    for (size_t b = b0; b < b1; ++b) {
      const size_t begin = b * kMomentBlock, end = std::min(g_.n, begin + kMomentBlock);
      for (size_t k = 0; k < n; ++k) {
        jumps[b] += RelaxGrains(g_, hs, h[k].x(), h[k].y(), st_, st_, begin, end, level_, true,
                                predict_ ? &hist_ : nullptr);
        jumps[b] += SweepWalls(h[k], begin, end);
        partial[b * n + k] = BlockMoments(b);
      }
    }
  });
  int total = 0;
  for (size_t k = 0; k < n; ++k) {
    out[k] = FilmMoments{};
    for (size_t b = 0; b < blocks; ++b) out[k] += partial[b * n + k];
  }
  for (int jb : jumps) total += jb;
  return total;
}

ReferenceQuasiStaticSolver::ReferenceQuasiStaticSolver(const SwFilm& film)
    : film_(film), theta_(film.size(), 0.0) {}

void ReferenceQuasiStaticSolver::Reset(double theta0) { theta_.assign(film_.size(), theta0); }

void ReferenceQuasiStaticSolver::Reset(std::vector<double> theta) {
  if (theta.size() != theta_.size())
    throw std::invalid_argument("quasi-static reset: one angle per grain expected");
  theta_ = std::move(theta);
}

Eigen::Vector2d ReferenceQuasiStaticSolver::MeanM() const {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (int i = 0; i < film_.size(); ++i)
    m += film_.grains()[i].weight * Eigen::Vector2d(std::cos(theta_[i]), std::sin(theta_[i]));
  return m;
}

int ReferenceQuasiStaticSolver::Step(const Eigen::Vector2d& h) {
  const double j = film_.options().coupling_A_per_m;
  const std::vector<double> start = theta_;
  int jumps = 0;
  Eigen::Vector2d mean = MeanM();
  // Mean-field coupling: iterate the grains against the ensemble mean to a fixed point.
  for (int iter = 0; iter < (j == 0 ? 1 : 100); ++iter) {
    jumps = 0;
    const Eigen::Vector2d hi = h + j * mean;
    for (int i = 0; i < film_.size(); ++i) {
      bool jumped = false;
      theta_[i] = FollowMinimum(film_, i, j == 0 ? theta_[i] : start[i], hi, &jumped);
      jumps += jumped ? 1 : 0;
      const double hp = film_.options().wall_propagation_A_per_m;
      if (hp > 0) {
        Eigen::Vector2d u;
        const double heff = film_.Anisotropy(i, &u), c = std::cos(theta_[i]),
                     s = std::sin(theta_[i]);
        if (WallTriggered(u, heff, hp, c, s, hi)) {
          const double th = FollowMinimum(film_, i, ReleaseStart(c, s, theta_[i], hi), hi, nullptr,
                                          /*long_steps=*/false);
          if ((std::cos(th) * u.x() + std::sin(th) * u.y()) * (c * u.x() + s * u.y()) < 0) {
            theta_[i] = th;
            ++jumps;
          }
        }
      }
    }
    if (j == 0) break;
    const Eigen::Vector2d next = MeanM();
    if ((next - mean).norm() < 1e-13) break;
    mean = next;
  }
  return jumps;
}

}  // namespace xmr::sensor
