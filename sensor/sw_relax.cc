#include "sensor/sw_relax.h"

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

// (c, s) rotated by d, |d| <= 0.02 rad.
template <class V>
XMR_ALWAYS_INLINE void Rotate(V c, V s, V d, V* cn, V* sn) {
  const V d2 = d * d;
  const V sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
  const V cd = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
  *cn = c * cd - s * sd;
  *sn = s * cd + c * sd;
}

template <class V>
struct Grain {
  V hk, cp, sp;
  // e / (mu0 Ms) [A/m] at (c, s), as SwFilm::Energy.
  XMR_ALWAYS_INLINE V Energy(V c, V s, V hs, V hx, V hy) const {
    const V a = s * cp - c * sp;  // sin(theta - psi)
    return 0.5 * hk * (a * a) + 0.5 * hs * (s * s) - (hx * c + hy * s);
  }
};

template <class V>
XMR_ALWAYS_INLINE int RelaxLanes(const GrainArrays& g, double hs_, double hx_, double hy_,
                                 const GrainStates& from, GrainStates& to, size_t i, size_t valid) {
  constexpr int W = simd::kLanes<V>;
  constexpr double kMaxStep = 0.02;  // [rad], as FollowMinimum
  const V hs = Splat<V>(hs_), hx = Splat<V>(hx_), hy = Splat<V>(hy_);
  const V zero = Splat<V>(0.0);
  const Grain<V> gr{Load<V>(g.hk.data() + i), Load<V>(g.cpsi.data() + i),
                    Load<V>(g.spsi.data() + i)};
  V c = Load<V>(from.c.data() + i), s = Load<V>(from.s.data() + i);
  V th = Load<V>(from.theta.data() + i);
  V lane;
  for (int l = 0; l < W; ++l) lane[l] = l;
  auto active = lane < static_cast<double>(valid);
  decltype(active) left = {};  // left the start's convex region
  V moved = zero;          // total rotation [rad]
  for (int it = 0; it < 2000 && Any(active); ++it) {
    const V a = s * gr.cp - c * gr.sp, b = c * gr.cp + s * gr.sp;  // sin, cos(theta - psi)
    const V grad = gr.hk * (a * b) + hs * (s * c) + (hx * s - hy * c);
    const V stiff = gr.hk * (b * b - a * a) + hs * (c * c - s * s) + (hx * c + hy * s);
    const auto convex = stiff > 0.0;
    V newton = -grad / stiff;
    newton = newton > kMaxStep ? Splat<V>(kMaxStep) : newton;
    newton = newton < -kMaxStep ? Splat<V>(-kMaxStep) : newton;
    const V downhill = grad > 0.0 ? Splat<V>(-kMaxStep) : Splat<V>(kMaxStep);
    V step = convex ? newton : downhill;
    left = left | (active & ~convex);
    V cn, sn;
    Rotate(c, s, step, &cn, &sn);
    // Halve a Newton step that climbs (not near the minimum, where the energy is flat to
    // rounding and Newton converges quadratically). The energies are needed only for such
    // steps; they are functions of (c, s), so computing them only then changes no bits.
    if (Any(active & convex & (Abs(step) > 1e-6))) {
      const V e = gr.Energy(c, s, hs, hx, hy);
      V en = gr.Energy(cn, sn, hs, hx, hy);
      for (int k = 0; k < 40; ++k) {
        const auto back = active & convex & (en > e) & (Abs(step) > 1e-6);
        if (!Any(back)) break;
        step = back ? step * 0.5 : step;
        V cb, sb;
        Rotate(c, s, step, &cb, &sb);
        const V eb = gr.Energy(cb, sb, hs, hx, hy);
        cn = back ? cb : cn;
        sn = back ? sb : sn;
        en = back ? eb : en;
      }
    }
    c = active ? cn : c;
    s = active ? sn : s;
    th = active ? th + step : th;
    moved = active ? moved + step : moved;
    active = active & ~(convex & (Abs(step) < kRelaxTolerance_rad));
  }
  // Back onto the unit circle (rotations drift by rounding); sqrt rounds correctly on every
  // level.
  V norm;
  for (int l = 0; l < W; ++l) norm[l] = std::sqrt(c[l] * c[l] + s[l] * s[l]);
  c = c / norm;
  s = s / norm;
  const auto jumped = left & (Abs(moved) > 0.05);
  int jumps = 0;
  for (int l = 0; l < W; ++l) jumps += jumped[l] != 0 ? 1 : 0;
  // Padding lanes keep their values.
  const auto real = lane < static_cast<double>(valid);
  Store(to.c.data() + i, real ? c : Load<V>(from.c.data() + i));
  Store(to.s.data() + i, real ? s : Load<V>(from.s.data() + i));
  Store(to.theta.data() + i, real ? th : Load<V>(from.theta.data() + i));
  return jumps;
}

template <class V>
XMR_ALWAYS_INLINE int RelaxRange(const GrainArrays& g, double hs, double hx, double hy,
                                 const GrainStates& from, GrainStates& to, size_t begin,
                                 size_t end) {
  constexpr size_t W = simd::kLanes<V>;
  int jumps = 0;
  for (size_t i = begin; i < end; i += W)
    jumps += RelaxLanes<V>(g, hs, hx, hy, from, to, i, std::min(W, end - i));
  return jumps;
}

int RelaxBaseline(const GrainArrays& g, double hs, double hx, double hy, const GrainStates& from,
                  GrainStates& to, size_t b, size_t e) {
  return RelaxRange<V2>(g, hs, hx, hy, from, to, b, e);
}
#if XMR_X86_KERNELS
__attribute__((target("arch=x86-64-v3"))) int RelaxAvx2(const GrainArrays& g, double hs,
                                                        double hx, double hy,
                                                        const GrainStates& from, GrainStates& to,
                                                        size_t b, size_t e) {
  return RelaxRange<V4>(g, hs, hx, hy, from, to, b, e);
}
__attribute__((target("arch=x86-64-v4"))) int RelaxAvx512(const GrainArrays& g, double hs,
                                                          double hx, double hy,
                                                          const GrainStates& from,
                                                          GrainStates& to, size_t b, size_t e) {
  return RelaxRange<V8>(g, hs, hx, hy, from, to, b, e);
}
#endif

}  // namespace

int RelaxGrains(const GrainArrays& g, double hs, double hx, double hy, const GrainStates& from,
                GrainStates& to, size_t begin, size_t end, SimdLevel level) {
  switch (SupportedSimd(level)) {
#if XMR_X86_KERNELS
    case SimdLevel::kAvx512:
      return RelaxAvx512(g, hs, hx, hy, from, to, begin, end);
    case SimdLevel::kAvx2:
      return RelaxAvx2(g, hs, hx, hy, from, to, begin, end);
#endif
    default:
      return RelaxBaseline(g, hs, hx, hy, from, to, begin, end);
  }
}

}  // namespace xmr::sensor
