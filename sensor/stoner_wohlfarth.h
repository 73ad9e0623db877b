#pragma once
// Stoner-Wohlfarth grain ensemble of a thin-film sensor strip (film frame: x along the strip,
// y across it in the film plane, z normal to the film).
//
// Grain i has a uniaxial anisotropy field H_K,i along its in-plane easy axis psi_i. In the plane,
// with m = (cos theta, sin theta), the energy density over mu0 Ms is [A/m]
//   e_i(theta) = (H_K,i / 2) sin^2(theta - psi_i) + (H_s / 2) sin^2(theta) - H_i . m
// where H_s = Ms (N_y - N_x) is the strip's shape anisotropy (Aharoni demagnetizing factors; a
// grain of the edge-domain ensemble adds its local shape field H_s,i) and
// H_i = H + J <m> the applied field plus an optional mean-field coupling J [A/m].
// A single grain switches on the astroid h_sw = (cos^{2/3} psi + sin^{2/3} psi)^{-3/2} H_K.
// Hysteresis in a rotating field stronger than H_K comes only from the spread of H_K and psi.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "xmrsim/common/simd.h"
#include "xmrsim/sensor/sw_relax.h"

namespace xmr::sensor {

struct SwGrain {
  double hk_A_per_m;     // anisotropy field H_K [A/m], >= 0
  double easy_axis_rad;  // in-plane easy axis psi, from the film's x axis [rad]
  double weight;         // share of the film's volume [1], sums to 1
  // Local shape field along the strip on top of the film's H_s [A/m], >= 0: the position-
  // dependent demagnetizing field of an edge-domain quadrature node (0 for drawn grains).
  double shape_A_per_m = 0.0;
};

enum class EasyAxisDistribution { kNormal, kIsotropic };

// How the film's distribution is represented.
//   kGrains: K drawn grains (stratified H_K quantiles) plus an optional hard fraction.
//   kEdgeQuadrature: a deterministic quadrature of a strip's local effective anisotropy: the
//     position-dependent transverse demagnetizing field of a strip of width w and thickness t,
//     N(y_e) = (1/pi) [atan(t / (2 y_e)) + atan(t / (2 (w - y_e)))] at distance y_e from an edge
//     (the field of the magnetic charges on the two edge faces in the mid-plane; the strip's
//     centre has N = (2/pi) atan(t/w) ~ 2t/(pi w), the edge N -> 1/2), times the intrinsic H_K
//     dispersion (lognormal) and easy-axis dispersion (normal). Each node is a grain with its
//     local shape field Ms N(y_e) along the strip (docs/film.md).
enum class Ensemble { kGrains, kEdgeQuadrature };

// The strip's outline seen by the edge quadrature. Each cell takes the local shape field of its
// nearest edge, easy along that edge's tangent (docs/film.md):
//   kIgnored: the long-strip limit, every cell belongs to a side edge (easy along x);
//   kSquare: a rectangle L x w; the cells nearest an end face are easy along y;
//   kRounded: a stadium (semicircular ends of radius w/2); the tangent of the end arcs covers
//     every direction evenly, so the end cells' easy axes are spread over [0, pi).
// The share of each kind at a distance y_e from the edge is the length of the line at y_e that
// is nearest to it: sides 2 (L - 2 y_e) and ends 2 (w - 2 y_e) for a rectangle, sides
// 2 (L - w) and arcs 2 pi (w/2 - y_e) for a stadium (L >= w for both).
enum class StripEnds { kIgnored, kSquare, kRounded };

// The cells an edge-quadrature film holds (FilmOptions::edge_part).
enum class EdgePart { kAll, kSides, kEnds };

struct FilmOptions {
  int grains = 64;                   // K
  double hk_median_A_per_m = 400.0;  // median of the lognormal H_K [A/m]
  double hk_sigma = 0.3;             // sigma of ln H_K [1]
  // H_K at the lognormal's quantiles (i + 1/2)/K instead of random draws, so that the hard tail
  // that makes the hysteresis is represented with few grains (easy axes stay random).
  bool stratified = true;
  // A hard fraction of the film (edges, pinning sites): its own lognormal H_K, isotropic easy
  // axes, represented by `hard_grains` extra grains sharing the weight hard_fraction. The bulk
  // grains share 1 - hard_fraction. This is where the hysteresis of a saturated film lives.
  double hard_fraction = 0.0;            // [1], 0 <= f < 1
  int hard_grains = 96;                  // grains representing the hard fraction
  double hard_hk_median_A_per_m = 16e3;  // [A/m]
  double hard_hk_sigma = 0.5;            // [1]
  // Spend the hard grains on the hysteretic window (window_lo..window_hi below, when known):
  // equal-probability strata of ln H_K inside it, hard_grains / 8 strata on each side of it,
  // each stratum weighted by its probability. Off: equal-probability strata of the whole
  // lognormal (the window holds a share of the grains equal to its probability).
  bool hard_window = false;
  EasyAxisDistribution easy_axis = EasyAxisDistribution::kNormal;
  double easy_axis_mean_deg = 0.0;               // mean easy axis [deg, film frame]
  double easy_axis_sigma_deg = 5.0;              // spread of the easy axis [deg]
  double ms_A_per_m = 8.0e5;                     // saturation magnetization (permalloy) [A/m]
  double length_m = 100e-6;                      // strip length along x [m]
  double width_m = 20e-6;                        // strip width along y [m]
  double thickness_m = 30e-9;                    // film thickness along z [m]
  std::optional<Eigen::Vector3d> demag_factors;  // override (Nx, Ny, Nz); default from the prism
  double coupling_A_per_m = 0.0;                 // mean-field coupling J [A/m]
  // Wall motion (Kondorsky): a grain in the well on one side of its anisotropy axis u (the
  // axis of its whole uniaxial energy, intrinsic plus shape) is swept into the other well by a
  // domain wall once the field along u, against its magnetization, exceeds this propagation
  // field: sign(m . u) (H . u) < -H_p, i.e. H_sw = H_p / |cos psi| (Kondorsky 1940). A grain
  // whose local anisotropy pins it far above the field (an edge cell) never reaches its own
  // astroid in a rotating field, but reverses each half turn as its edge domain is swept, a
  // lag asin(H_p / H) past its hard axis (docs/film.md). 0 = no wall motion (Stoner-Wohlfarth
  // switching only). Quasi-static solver, no coupling [A/m].
  double wall_propagation_A_per_m = 0.0;
  double damping = 0.02;  // Gilbert alpha for the LLG solver [1], > 0
  Ensemble ensemble = Ensemble::kGrains;
  // Edge quadrature: nodes across the half width (log-spaced in the distance from the edge,
  // from t/20; the strip within t/20 of the edge is one node), over ln H_K and over the easy
  // axis (equal-probability strata of the normal distributions). Grains = product.
  int edge_nodes = 64, hk_nodes = 3, axis_nodes = 3;
  // The outline, and the tangent nodes of a rounded end's arc (even in [0, pi); the end cells
  // of a rounded strip take no axis nodes: their tangents spread far wider than the axes).
  StripEnds ends = StripEnds::kIgnored;
  int end_nodes = 16;
  // A rounded end's tangent nodes lie at pi (e + stagger) / end_nodes + ends_tangent_offset_rad
  // in the film frame. A strip turned by a on a chip whose induced axis is the chip's
  // (easy_axis_frame: chip) takes -a, so that every strip's end cells, seen from the chip, are
  // one set: an H_K stratum belongs to a chip-frame tangent, whatever the strip's direction.
  double ends_tangent_offset_rad = 0.0;
  // Which cells of the edge quadrature the film holds: all of them, or only the sides' or only
  // the ends' (each with its share of the strip's area as weight, not renormalized), so that a
  // chip's strips can share one set of end cells (sim/encoder.cc).
  EdgePart edge_part = EdgePart::kAll;
  // The gap to the neighbouring parallel strips of the element's array [m] (the strips of a
  // bridge arm's meander lie side by side, a gap apart); 0 = an isolated strip. The side cells
  // then take the local field of every strip's edge charges (StripTransverseDemag), which falls
  // as 1/y^2 instead of 1/y beyond the gap. Edge quadrature only.
  double array_gap_m = 0.0;
  // The field magnitudes the film will see [A/m] (0 = unknown). When known, edge_nodes are
  // spent where the hysteresis is, on local shape fields from window_lo to window_hi (uniform
  // in ln H_s: the rotating-field window H < H_s < 2H of every field met, with a margin), and 8
  // nodes cover the rest of the strip, whose grains follow the field or stay pinned smoothly.
  double window_lo_A_per_m = 0, window_hi_A_per_m = 0;
  uint64_t seed = 1;
  bool IsValid(std::string* why) const;
};

// The immutable film model: grains, shape anisotropy, coupling.
class SwFilm {
 public:
  explicit SwFilm(const FilmOptions& options);                      // draws K grains (seeded)
  SwFilm(const FilmOptions& options, std::vector<SwGrain> grains);  // given grains
  const FilmOptions& options() const { return o_; }
  const std::vector<SwGrain>& grains() const { return grains_; }
  int size() const { return static_cast<int>(grains_.size()); }
  const Eigen::Vector3d& demag_factors() const { return n_; }
  double shape_field_A_per_m() const { return hs_; }  // H_s = Ms (Ny - Nx)

  // e_i, de_i/dtheta, d2e_i/dtheta2 for an in-plane field h [A/m] (coupling included in h).
  double Energy(int i, double theta, const Eigen::Vector2d& h) const;
  double Torque(int i, double theta, const Eigen::Vector2d& h) const;
  double Stiffness(int i, double theta, const Eigen::Vector2d& h) const;
  // Grain i's anisotropy: its intrinsic H_K along psi and the shape field along x add to one
  // uniaxial energy -(H_eff / 4) cos 2 (theta - psi_eff). Returns H_eff [A/m] (0: no wells)
  // and the axis (cos psi_eff, sin psi_eff) in *axis.
  double Anisotropy(int i, Eigen::Vector2d* axis) const;

 private:
  void Init();
  FilmOptions o_;
  std::vector<SwGrain> grains_;
  Eigen::Vector3d n_;
  double hs_ = 0;
};

// The local transverse demagnetizing factor N(y) in the mid-plane of a thin strip (width w,
// thickness t) magnetized uniformly across, at a distance y from one edge (0 < y < w): the field
// of the charges on the edge faces, -Ms N(y). Isolated strip (gap <= 0):
//   N(y) = (1/pi) [atan(t / (2 y)) + atan(t / (2 (w - y)))].
// In an infinite array of such strips a gap g apart (pitch p = w + g), every strip's faces add;
// the own and the nearest neighbours' faces exactly, the others in the thin limit
// atan(x) ~ x, where the sum over the array is closed: (t / (2 p)) [cot(pi y / p) +
// cot(pi (w - y) / p)] (the partial fractions of the cotangent). g -> infinity is the isolated
// strip, g -> 0 a continuous film (N -> 0).
double StripTransverseDemag(double y_m, double width_m, double thickness_m, double gap_m);

// Switching field of one grain on the astroid, in units of H_K, for a field at psi from the axis.
double AstroidSwitchingField(double psi_rad);

// From theta0, the grain slides down its energy to the local minimum it is in (or, when that
// minimum has vanished, to the next one: an irreversible jump, reported in *jumped). The step
// bounds are sw_relax.h's; without `long_steps` a jumping grain keeps the short ones (a wall's
// released grain, as RelaxGrains).
double FollowMinimum(const SwFilm& film, int i, double theta0, const Eigen::Vector2d& h,
                     bool* jumped, bool long_steps = true);

// Film moments: the weighted in-plane averages a bridge reads, <m_x>, <m_y>, <m_x^2>,
// <m_x m_y>, <m_y^2> (and <m_z> for out-of-plane states). Sums run over blocks of kMomentBlock
// grains in index order and then over the blocks in order, whatever the threads.
struct FilmMoments {
  double mx = 0, my = 0, mz = 0, mxx = 0, mxy = 0, myy = 0;
  // Adds a block's or a part's moments (the same frame; weights are not renormalized).
  FilmMoments& operator+=(const FilmMoments& b) {
    mx += b.mx;
    my += b.my;
    mz += b.mz;
    mxx += b.mxx;
    mxy += b.mxy;
    myy += b.myy;
    return *this;
  }
};
constexpr size_t kMomentBlock = 64;

// Quasi-static solver: each grain follows its local energy minimum as the field changes. The
// fast relaxation of sw_relax.h (structure of arrays, SIMD across grains at `level`, the same
// bits on every level), warm-started from the previous field.
class QuasiStaticSolver {
 public:
  explicit QuasiStaticSolver(const SwFilm& film, SimdLevel level = kDefaultGrainKernels);
  void Reset(double theta0_rad);  // every grain at theta0
  void Reset(std::vector<double> theta);
  // Moves to the in-plane field h [A/m]; returns how many grains jumped irreversibly.
  int Step(const Eigen::Vector2d& h);
  // Steps through h[0..n) and writes the film's moments after each step to out[0..n); returns
  // the jumps. Without coupling and for n >= 64 the grain blocks run on `threads` threads; the
  // result is the same bits as n calls of Step whatever the thread count.
  int Run(const Eigen::Vector2d* h, size_t n, FilmMoments* out, int threads = 1);
  std::vector<double> theta() const;  // unwrapped angles [rad]
  const GrainStates& states() const { return st_; }
  FilmMoments Moments() const;
  Eigen::Vector2d MeanM() const;  // weighted <m> (in-plane)
  const SwFilm& film() const { return film_; }
  SimdLevel level() const { return level_; }
  // The predicted warm start (sw_relax.h, GrainHistory), on by default. Off gives the plain warm
  // start from the previous angle: the baseline bench/film_bench times it against. Both reach
  // the same minima within the stopping tolerance.
  void set_predicted_start(bool on) { predict_ = on; }

 private:
  FilmMoments BlockMoments(size_t block) const;
  const SwFilm& film_;
  SimdLevel level_;
  GrainArrays g_;
  GrainStates st_, start_;
  GrainHistory hist_;  // the warm start's predictor (without coupling)
  bool predict_ = true;
  std::vector<double> ux_, uy_, heff_;  // each grain's anisotropy, for wall motion
  // Wall motion on grains [begin, end) after their relaxation in field h; returns the sweeps.
  int SweepWalls(const Eigen::Vector2d& h, size_t begin, size_t end);
};

// The solver before the fast relaxation, kept as the reference it is checked and benchmarked
// against: FollowMinimum on every grain, with the trigonometry of SwFilm's energy functions.
class ReferenceQuasiStaticSolver {
 public:
  explicit ReferenceQuasiStaticSolver(const SwFilm& film);
  void Reset(double theta0_rad);
  void Reset(std::vector<double> theta);
  int Step(const Eigen::Vector2d& h);
  const std::vector<double>& theta() const { return theta_; }
  Eigen::Vector2d MeanM() const;
  const SwFilm& film() const { return film_; }

 private:
  const SwFilm& film_;
  std::vector<double> theta_;
};

}  // namespace xmr::sensor
