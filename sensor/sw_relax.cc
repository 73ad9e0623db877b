#include "xmrsim/sensor/sw_relax.h"

#include <algorithm>
#include <cmath>

// The vector helpers are always inlined, so no vector crosses a call boundary.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace xmr::sensor {
namespace {

using simd::Any;
using simd::Load;
using simd::Splat;
using simd::Store;
using simd::V2;
using simd::V4;
using simd::V8;

template <class V>
XMR_ALWAYS_INLINE V Abs(V x) {
  return x < 0.0 ? -x : x;
}

// (c, s) rotated by d, |d| <= kJumpStep_rad (0.25 rad): the series of sin d to d^11 and of
// cos d to d^12, whose first omitted terms are below 3e-18, as polynomials in x = d^2 evaluated
// in Estrin's form (pairs of terms side by side, joined by powers of x^2), which shortens the
// chain of dependent multiplications that bounds the iteration's speed.
template <class V>
XMR_ALWAYS_INLINE void Rotate(V c, V s, V d, V* cn, V* sn) {
  const V x = d * d, x2 = x * x;
  const V s01 = 1.0 - x * (1.0 / 6.0), s23 = (1.0 / 120.0) - x * (1.0 / 5040.0),
          s45 = (1.0 / 362880.0) - x * (1.0 / 39916800.0);
  const V sd = d * (s01 + x2 * (s23 + x2 * s45));
  const V c01 = 1.0 - x * 0.5, c23 = (1.0 / 24.0) - x * (1.0 / 720.0),
          c45 = (1.0 / 40320.0) - x * (1.0 / 3628800.0);
  const V cd = c01 + x2 * (c23 + x2 * (c45 + x2 * (1.0 / 479001600.0)));
  *cn = c * cd - s * sd;
  *sn = s * cd + c * sd;
}

// The same for |d| <= kFollowStep_rad (0.02 rad), the steps of a grain that follows its minimum:
// sin d to d^7 and cos d to d^8, whose first omitted terms are below 2e-21 there; half the
// multiplications of Rotate.
template <class V>
XMR_ALWAYS_INLINE void RotateShort(V c, V s, V d, V* cn, V* sn) {
  const V x = d * d, x2 = x * x;
  const V sd = d * ((1.0 - x * (1.0 / 6.0)) + x2 * ((1.0 / 120.0) - x * (1.0 / 5040.0)));
  const V cd = (1.0 - x * 0.5) + x2 * (((1.0 / 24.0) - x * (1.0 / 720.0)) + x2 * (1.0 / 40320.0));
  *cn = c * cd - s * sd;
  *sn = s * cd + c * sd;
}
static_assert(kFollowStep_rad <= 0.02, "RotateShort's series are truncated for |d| <= 0.02");

template <class V>
struct Grain {
  V hk, cp, sp, hs;  // H_K, cos psi, sin psi, the grain's shape field (film's + local)
  // e / (mu0 Ms) [A/m] at (c, s), as SwFilm::Energy.
  XMR_ALWAYS_INLINE V Energy(V c, V s, V hx, V hy) const {
    const V a = s * cp - c * sp;  // sin(theta - psi)
    return 0.5 * hk * (a * a) + 0.5 * hs * (s * s) - (hx * c + hy * s);
  }
  // d^2 e / d theta^2 at (c, s), as SwFilm::Stiffness (always inlined: no vector may cross a call
  // boundary of the target-specific kernels).
  XMR_ALWAYS_INLINE V Stiffness(V c, V s, V hx, V hy) const {
    const V a = s * cp - c * sp, b = c * cp + s * sp;  // sin, cos(theta - psi)
    return hk * (b * b - a * a) + hs * (c * c - s * s) + (hx * c + hy * s);
  }
};

// G vectors of W lanes side by side: each lane runs its own iteration (a lane that has
// converged is frozen by the selects), and independent vectors hide the latency of the
// iteration's dependency chain (division, rotation, energy). Every operation on a lane uses only
// that lane's values (the branches on Any() only skip work no lane needs), so a lane's bits do
// not depend on which lanes share its vector: that is what lets every SIMD level give the same
// bits, and what lets a lane that needs many iterations finish in another vector (RelaxRange).
template <class V>
using Mask = decltype(V{} < V{});

template <class V, int G>
struct Lanes {
  Grain<V> gr[G];
  V c[G], s[G], th[G], moved[G], iters[G];  // moved: total rotation [rad]; iters: iterations
  Mask<V> active[G], left[G];               // left: left the start's convex region
};

constexpr double kMaxIterations = 2000;  // per grain and field

// One iteration of every active lane; returns false (doing nothing) when no lane is active.
template <class V, int G>
XMR_ALWAYS_INLINE bool Iterate(Lanes<V, G>& L, V hx, V hy, bool long_steps) {
  constexpr double kMaxStep = kFollowStep_rad;
  using M = Mask<V>;
  M any = M{};
  for (int q = 0; q < G; ++q) {
    L.active[q] = L.active[q] & (L.iters[q] < kMaxIterations);
    any = any | L.active[q];
  }
  if (!Any(any)) return false;
  V step[G], cn[G], sn[G];
  M convex[G], far[G], done[G], need = M{};
  for (int q = 0; q < G; ++q) {
    const Grain<V>& r = L.gr[q];
    const V c = L.c[q], s = L.s[q];
    const V a = s * r.cp - c * r.sp, b = c * r.cp + s * r.sp;  // sin, cos(th - psi)
    const V zee = hx * s - hy * c;
    const V grad = r.hk * (a * b) + r.hs * (s * c) + zee;
    const V stiff = r.Stiffness(c, s, hx, hy);
    // The torque's second derivative: the anisotropy terms are sin 2x, so theirs is -4 times
    // their share of the torque; the field's term is its own negative.
    const V third = -4.0 * (grad - zee) - zee;
    convex[q] = stiff > 0.0;
    L.left[q] = L.left[q] | (L.active[q] & ~convex[q]);
    // A grain that jumped (its start's minimum vanished) descends in longer steps.
    far[q] = L.left[q] & (Abs(L.moved[q]) > kJumpMoved_rad) & (long_steps ? ~M{} : M{});
    const V cap = far[q] ? Splat<V>(kJumpStep_rad) : Splat<V>(kMaxStep);
    // Halley's step (cubic convergence) where its denominator keeps Newton's sign, else
    // Newton's.
    const V den = 2.0 * (stiff * stiff) - grad * third;
    const M halley = den > stiff * stiff;
    V newton = (halley ? -2.0 * (grad * stiff) : -grad) / (halley ? den : stiff);
    newton = newton > cap ? cap : newton;
    newton = newton < -cap ? -cap : newton;
    const V downhill = grad > 0.0 ? -cap : cap;
    step[q] = convex[q] ? newton : downhill;
    // Converged: Halley's step d leaves about (T / (2 S))^2 |d|^3, so stop where that is below
    // kRelaxResidual_rad and d below kRelaxTolerance_rad. Newton's step, where Halley's falls
    // back (there |T d| >= S), leaves T d^2 / (2 S); the same test then passes only for
    // |d| < 4 kRelaxResidual_rad and keeps that below 2 kRelaxResidual_rad.
    {
      const V st = Abs(step[q]), t = step[q] * third;
      done[q] = convex[q] & (st < kRelaxTolerance_rad) &
                (st * (t * t) < (4.0 * kRelaxResidual_rad) * (stiff * stiff));
    }
    // Only a jumping grain steps beyond kFollowStep_rad. The long series is computed where a
    // lane needs it and chosen per lane, so a grain's bits never depend on its neighbours.
    RotateShort(c, s, step[q], &cn[q], &sn[q]);
    if (Any(far[q])) {
      V cl, sl;
      Rotate(c, s, step[q], &cl, &sl);
      cn[q] = far[q] ? cl : cn[q];
      sn[q] = far[q] ? sl : sn[q];
    }
    need = need | (L.active[q] & convex[q] & (Abs(step[q]) > 1e-4)) | (L.active[q] & far[q]);
  }
  // Halve a convex step above 1e-4 rad that climbs, and a jumping grain's long downhill step
  // down to the short one. A step d from the basin's own quadratic model climbs only where
  // E(th + d) - E(th) ~ -S d^2 / 2 (1 - T d / (3 S)) turns positive, |T d| > 3 S: below
  // 1e-4 rad only within S < 3e-5 |T| of a vanishing minimum, where the remainder test
  // keeps the grain iterating (FollowMinimum checks from 1e-6 rad; the same minima, 6e-12 rad).
  // The energies are needed only for such steps; they are functions of (c, s), so computing
  // them only then changes no bits.
  if (Any(need)) {
    V e[G], en[G];
    for (int q = 0; q < G; ++q) {
      e[q] = L.gr[q].Energy(L.c[q], L.s[q], hx, hy);
      en[q] = L.gr[q].Energy(cn[q], sn[q], hx, hy);
    }
    for (int k = 0; k < 40; ++k) {
      M back[G], any_back = M{};
      for (int q = 0; q < G; ++q) {
        back[q] = L.active[q] & (en[q] > e[q]) &
                  ((convex[q] & (Abs(step[q]) > 1e-4)) | (~convex[q] & (Abs(step[q]) > kMaxStep)));
        any_back = any_back | back[q];
      }
      if (!Any(any_back)) break;
      for (int q = 0; q < G; ++q) {
        step[q] = back[q] ? step[q] * 0.5 : step[q];
        V cb, sb;
        Rotate(L.c[q], L.s[q], step[q], &cb, &sb);
        const V eb = L.gr[q].Energy(cb, sb, hx, hy);
        done[q] = done[q] & ~back[q];  // a halved step is not the converged one
        cn[q] = back[q] ? cb : cn[q];
        sn[q] = back[q] ? sb : sn[q];
        en[q] = back[q] ? eb : en[q];
      }
    }
  }
  for (int q = 0; q < G; ++q) {
    const M a = L.active[q];
    L.c[q] = a ? cn[q] : L.c[q];
    L.s[q] = a ? sn[q] : L.s[q];
    L.th[q] = a ? L.th[q] + step[q] : L.th[q];
    L.moved[q] = a ? L.moved[q] + step[q] : L.moved[q];
    L.iters[q] = a ? L.iters[q] + 1.0 : L.iters[q];
    L.active[q] = a & ~done[q];
  }
  return true;
}

// Back onto the unit circle (rotations drift by rounding, about 1e-16 per step): one Newton step
// for 1/sqrt(r) at r = c^2 + s^2 near 1, 1 - (r - 1)/2, whose error is 3 (r - 1)^2 / 8, below
// rounding; no division or square root.
template <class V>
XMR_ALWAYS_INLINE void Normalize(V c, V s, V* cq, V* sq) {
  const V r = c * c + s * s;
  const V scale = 1.5 - 0.5 * r;
  *cq = c * scale;
  *sq = s * scale;
}

// A lane still iterating after kFirstPassIterations, to be finished in a vector of such lanes.
struct PendingLane {
  size_t i;                            // grain
  double c, s, th, moved, iters, th0;  // its state
  bool left;
};
// Most grains settle in one iteration from the predicted start (sw_relax.h); a vector whose lanes
// need more waits for its slowest. After this many iterations the lanes still active leave their
// vector and finish packed with the other such lanes of the range. pipeline_bench end to end, one
// core, against no deferral in the same round: amr_default 300 -> 236 ms, tmr_default 1,223 ->
// 1,141 ms, amr_edge_strip 1,153 -> 1,108 ms; deferring after 2 or 3 iterations gained less.
constexpr int kFirstPassIterations = 1;

// The first pass over grains [i, i + valid): the start (predicted where history says so) and
// kFirstPassIterations iterations. Finished lanes are stored; the others go to `pending`.
template <class V, int G>
XMR_ALWAYS_INLINE int RelaxLanes(const GrainArrays& g, double hs_, double hx_, double hy_,
                                 const GrainStates& from, GrainStates& to, size_t i, size_t valid,
                                 bool long_steps, GrainHistory* history,
                                 std::vector<PendingLane>& pending) {
  constexpr int W = simd::kLanes<V>;
  constexpr double kMaxStep = kFollowStep_rad;
  using M = Mask<V>;
  const V hx = Splat<V>(hx_), hy = Splat<V>(hy_);
  Lanes<V, G> L;
  V th0[G];
  M real[G];
  // The bound on |S''| less the anisotropies' share: the field's magnitude.
  const double h_abs = std::sqrt(hx_ * hx_ + hy_ * hy_);
  for (int q = 0; q < G; ++q) {
    const size_t o = i + static_cast<size_t>(q * W);
    L.gr[q] = Grain<V>{Load<V>(g.hk.data() + o), Load<V>(g.cpsi.data() + o),
                       Load<V>(g.spsi.data() + o), hs_ + Load<V>(g.shape.data() + o)};
    V c = Load<V>(from.c.data() + o), s = Load<V>(from.s.data() + o),
      th = Load<V>(from.theta.data() + o), moved = Splat<V>(0.0);
    V lane;
    for (int l = 0; l < W; ++l) lane[l] = q * W + l;
    real[q] = lane < static_cast<double>(valid);
    th0[q] = th;
    if (history != nullptr) {
      const Grain<V>& r = L.gr[q];
      const V d1 = Load<V>(history->d1.data() + o), d2 = Load<V>(history->d2.data() + o);
      const V d = 2.0 * d1 - d2;
      V cp, sp;
      RotateShort(c, s, d, &cp, &sp);  // only |d| <= kFollowStep_rad is taken
      // S'' = -4 H_K cos 2(th - psi) - 4 hs cos 2 th - h.m: |S''| <= 4 H_K + 4 |hs| + |h|.
      const V bound = (4.0 * r.hk + 4.0 * Abs(r.hs) + h_abs) * (d * d) * 0.125;
      // d = 0 is taken too: it rotates to the same point exactly.
      const M take = real[q] & (Abs(d) <= kMaxStep) & (r.Stiffness(c, s, hx, hy) > bound) &
                     (r.Stiffness(cp, sp, hx, hy) > bound);
      c = take ? cp : c;
      s = take ? sp : s;
      th = take ? th + d : th;
      moved = take ? d : moved;
    }
    L.c[q] = c;
    L.s[q] = s;
    L.th[q] = th;
    L.moved[q] = moved;
    L.iters[q] = Splat<V>(0.0);
    L.active[q] = real[q];
    L.left[q] = M{};
  }
  for (int it = 0; it < kFirstPassIterations; ++it)
    if (!Iterate(L, hx, hy, long_steps)) break;
  int jumps = 0;
  for (int q = 0; q < G; ++q) {
    V cq, sq;
    Normalize(L.c[q], L.s[q], &cq, &sq);
    const M jumped = L.left[q] & (Abs(L.moved[q]) > kJumpMoved_rad) & ~L.active[q];
    const size_t o = i + static_cast<size_t>(q * W);
    for (int l = 0; l < W; ++l) {
      jumps += jumped[l] != 0 ? 1 : 0;
      if (L.active[q][l] != 0)
        pending.push_back({o + static_cast<size_t>(l), L.c[q][l], L.s[q][l], L.th[q][l],
                           L.moved[q][l], L.iters[q][l], th0[q][l], L.left[q][l] != 0});
    }
    // Padding lanes keep their values; a pending lane's are overwritten when it finishes.
    Store(to.c.data() + o, real[q] ? cq : Load<V>(from.c.data() + o));
    Store(to.s.data() + o, real[q] ? sq : Load<V>(from.s.data() + o));
    Store(to.theta.data() + o, real[q] ? L.th[q] : Load<V>(from.theta.data() + o));
    if (history != nullptr) {
      const V d1 = Load<V>(history->d1.data() + o);
      Store(history->d2.data() + o, real[q] ? d1 : Load<V>(history->d2.data() + o));
      Store(history->d1.data() + o, real[q] ? L.th[q] - th0[q] : d1);
    }
  }
  return jumps;
}

// The pending lanes, G W at a time, iterated to the end from the state they left with.
template <class V, int G>
XMR_ALWAYS_INLINE int FinishPending(const GrainArrays& g, double hs_, double hx_, double hy_,
                                    GrainStates& to, bool long_steps, GrainHistory* history,
                                    const std::vector<PendingLane>& pending) {
  constexpr int W = simd::kLanes<V>;
  const V hx = Splat<V>(hx_), hy = Splat<V>(hy_);
  int jumps = 0;
  for (size_t p0 = 0; p0 < pending.size(); p0 += static_cast<size_t>(G * W)) {
    Lanes<V, G> L;
    for (int q = 0; q < G; ++q) {
      V hk = Splat<V>(0.0), cp = Splat<V>(1.0), sp = Splat<V>(0.0), sh = Splat<V>(0.0),
        c = Splat<V>(1.0), s = Splat<V>(0.0), th = Splat<V>(0.0), mv = Splat<V>(0.0),
        its = Splat<V>(0.0), act = Splat<V>(0.0), lf = Splat<V>(0.0);
      for (int l = 0; l < W; ++l) {
        const size_t p = p0 + static_cast<size_t>(q * W + l);
        if (p >= pending.size()) break;
        const PendingLane& e = pending[p];
        hk[l] = g.hk[e.i];
        cp[l] = g.cpsi[e.i];
        sp[l] = g.spsi[e.i];
        sh[l] = g.shape[e.i];
        c[l] = e.c;
        s[l] = e.s;
        th[l] = e.th;
        mv[l] = e.moved;
        its[l] = e.iters;
        act[l] = 1.0;
        lf[l] = e.left ? 1.0 : 0.0;
      }
      L.gr[q] = Grain<V>{hk, cp, sp, hs_ + sh};
      L.c[q] = c;
      L.s[q] = s;
      L.th[q] = th;
      L.moved[q] = mv;
      L.iters[q] = its;
      L.active[q] = act > 0.5;
      L.left[q] = lf > 0.5;
    }
    while (Iterate(L, hx, hy, long_steps)) {
    }
    for (int q = 0; q < G; ++q) {
      V cq, sq;
      Normalize(L.c[q], L.s[q], &cq, &sq);
      const Mask<V> jumped = L.left[q] & (Abs(L.moved[q]) > kJumpMoved_rad);
      for (int l = 0; l < W; ++l) {
        const size_t p = p0 + static_cast<size_t>(q * W + l);
        if (p >= pending.size()) break;
        const PendingLane& e = pending[p];
        jumps += jumped[l] != 0 ? 1 : 0;
        to.c[e.i] = cq[l];
        to.s[e.i] = sq[l];
        to.theta[e.i] = L.th[q][l];
        if (history != nullptr) history->d1[e.i] = L.th[q][l] - e.th0;
      }
    }
  }
  return jumps;
}

template <class V>
XMR_ALWAYS_INLINE int RelaxRange(const GrainArrays& g, double hs, double hx, double hy,
                                 const GrainStates& from, GrainStates& to, size_t begin, size_t end,
                                 bool long_steps, GrainHistory* history) {
  constexpr int G = 2;
  constexpr size_t W = simd::kLanes<V> * G;
  // One buffer per thread and kernel level, reused from field to field.
  static thread_local std::vector<PendingLane> pending;
  pending.clear();
  int jumps = 0;
  for (size_t i = begin; i < end; i += W)
    jumps += RelaxLanes<V, G>(g, hs, hx, hy, from, to, i, std::min(W, end - i), long_steps, history,
                              pending);
  return jumps + FinishPending<V, G>(g, hs, hx, hy, to, long_steps, history, pending);
}

int RelaxBaseline(const GrainArrays& g, double hs, double hx, double hy, const GrainStates& from,
                  GrainStates& to, size_t b, size_t e, bool long_steps, GrainHistory* history) {
  return RelaxRange<V2>(g, hs, hx, hy, from, to, b, e, long_steps, history);
}
#if XMR_X86_KERNELS
__attribute__((target("arch=x86-64-v3"))) int RelaxAvx2(const GrainArrays& g, double hs, double hx,
                                                        double hy, const GrainStates& from,
                                                        GrainStates& to, size_t b, size_t e,
                                                        bool long_steps, GrainHistory* history) {
  return RelaxRange<V4>(g, hs, hx, hy, from, to, b, e, long_steps, history);
}
__attribute__((target("arch=x86-64-v4"))) int RelaxAvx512(const GrainArrays& g, double hs,
                                                          double hx, double hy,
                                                          const GrainStates& from, GrainStates& to,
                                                          size_t b, size_t e, bool long_steps,
                                                          GrainHistory* history) {
  return RelaxRange<V8>(g, hs, hx, hy, from, to, b, e, long_steps, history);
}
#endif

}  // namespace

int RelaxGrains(const GrainArrays& g, double hs, double hx, double hy, const GrainStates& from,
                GrainStates& to, size_t begin, size_t end, SimdLevel level, bool long_steps,
                GrainHistory* history) {
  switch (SupportedSimd(level)) {
#if XMR_X86_KERNELS
    case SimdLevel::kAvx512:
      return RelaxAvx512(g, hs, hx, hy, from, to, begin, end, long_steps, history);
    case SimdLevel::kAvx2:
      return RelaxAvx2(g, hs, hx, hy, from, to, begin, end, long_steps, history);
#endif
    default:
      return RelaxBaseline(g, hs, hx, hy, from, to, begin, end, long_steps, history);
  }
}

}  // namespace xmr::sensor
