#pragma once
// The fast quasi-static relaxation of Stoner-Wohlfarth grains, structure of arrays and SIMD
// across grains (common/simd.h: AVX-512, AVX2 or the portable build, picked at run time, the same
// bits on every level).
//
// Each grain carries its magnetization as a unit vector (c, s) = (cos theta, sin theta) and its
// unwrapped angle theta. In that form the energy, torque and stiffness of SwFilm are polynomials
// in c, s and the precomputed (cos psi, sin psi): no trigonometric call per iterate. A step of
// d rad rotates (c, s) by d with sin d and cos d from their Taylor series (|d| <= 0.25 rad: the
// truncation is below 3e-18). The iteration is FollowMinimum's (stoner_wohlfarth.h), with the
// same jump rule: Newton (here Halley's third-order step) inside a convex basin clamped to 0.02
// rad, bounded downhill steps elsewhere, halving a step that climbs; a grain that left its start's
// convex region and moved by more than 0.05 rad jumped, and descends from there in steps of up to
// 0.25 rad. It stops as kRelaxTolerance_rad says.

#include <cstddef>
#include <vector>

#include "xmrsim/common/simd.h"

namespace xmr::sensor {

// Stop after a Halley step d (cubic convergence: the angle left is about (T / (2 S))^2 |d|^3,
// with S and T the torque's first and second derivatives) when |d| is below
// kRelaxTolerance_rad and that estimate below kRelaxResidual_rad. Near a vanishing minimum S is
// small and the estimate, not |d|, decides. Newton's step with a fixed 1e-7 rad bound, which
// this replaced, took 48% more iterations for the same answer (to 1e-11 rad).
constexpr double kRelaxTolerance_rad = 1e-4;
constexpr double kRelaxResidual_rad = 1e-12;

// The descent's step bounds, shared with FollowMinimum: steps of at most kFollowStep_rad while a
// grain follows its minimum; once it has left its start's convex region and moved by more than
// kJumpMoved_rad (it jumped: its minimum vanished, and one minimum is left), steps of up to
// kJumpStep_rad, each halved while it climbs. The grain then descends to the same minimum in
// about a tenth of the iterations: a jump crosses 1.5-3 rad.
constexpr double kFollowStep_rad = 0.02;
constexpr double kJumpMoved_rad = 0.05;
constexpr double kJumpStep_rad = 0.25;

// The level the solvers pick by default: AVX2 where the processor has it. AVX-512 gives the
// same bits but measured slower on this kernel (film_bench: 51 against 68 M grain-steps/s
// on one core; 40 against 70 M with the predicted start): a vector iterates until its slowest
// grain converges, and 8 lanes wait longer than 4.
constexpr SimdLevel kDefaultGrainKernels = SimdLevel::kAvx2;

// Grain parameters as arrays, padded to a multiple of 16 lanes (the padding never runs).
struct GrainArrays {
  size_t n = 0;                        // grains
  std::vector<double> hk, cpsi, spsi;  // H_K [A/m]; cos, sin of the easy axis
  std::vector<double> shape;           // local shape field along the strip [A/m]
  std::vector<double> weight;          // volume share [1] (0 in the padding)
};

// Grain states, the same padding.
struct GrainStates {
  std::vector<double> c, s, theta;  // unit vector and unwrapped angle [rad]
};

// Each grain's last two changes of angle from one field to the next, theta_k - theta_{k-1} and
// theta_{k-1} - theta_{k-2} [rad], the same padding: the warm start's predictor.
struct GrainHistory {
  std::vector<double> d1, d2;
};

// Relaxes grains [begin, end) (begin a multiple of 16) in the in-plane field (hx, hy) [A/m] with
// the film's shape field hs [A/m] (plus each grain's local one), starting from `from` and writing
// to `to` (they may be the same). Returns how many grains jumped irreversibly. Without
// `long_steps`, a jumping grain keeps the short steps: for a wall's released grain, which starts
// away from any minimum while two wells exist, so that it settles in the well it was released
// into.
//
// With a `history` (from == to then), a grain starts from its angle extrapolated quadratically,
// theta + 2 d1 - d2, where that start provably lies in its own basin: the step is at most
// kFollowStep_rad and the stiffness S at both ends exceeds max|S''| |step|^2 / 8, so that the
// energy is convex on the whole segment between them. Both starts then descend to the same
// minimum, or out of the same convex region (a jump), and the result differs only within the
// stopping tolerance. A smoothly turning grain's prediction is close enough to stop after one
// iteration instead of two. The history is updated with the grain's change.
//
// Grains still iterating after the first iteration leave their vector and finish packed with
// the range's other such grains. A grain's arithmetic uses only its own lane, so neither the
// packing nor the SIMD level changes its bits.
int RelaxGrains(const GrainArrays& g, double hs, double hx, double hy, const GrainStates& from,
                GrainStates& to, size_t begin, size_t end, SimdLevel level, bool long_steps = true,
                GrainHistory* history = nullptr);

}  // namespace xmr::sensor
