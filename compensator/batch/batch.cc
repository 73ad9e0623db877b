#include "xmrsim/compensator/batch/batch.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "xmrsim/common/errors.h"
#include "xmrsim/common/parallel.h"
#include "xmrsim/common/simd.h"
#include "xmrsim/compensator/angle.h"

// On x86-64 the lane kernels are also built for AVX2 and AVX-512 and picked at run time (see
// common/simd.h: same operations in the same order on every level).
// The vector helpers are always inlined, so no vector crosses a call boundary.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace xmr::compensator {
namespace {

// ---------------------------------------------------------------------------------------------
// Shared pieces.

// The coefficients of the streaming model (lagging_domain.h), with the output wrap thresholds
// of the branch-free selects.
struct Model {
  LaggingDomainCoefficients<double> c;
  const double* phi;
  const double* w;
  size_t nd;
  double period;  // 0 = no wrapping
  // Thresholds chosen so that the branch-free selects never fire without wrapping.
  double wrap_hi, wrap_lo, out_lo, out_hi;

  explicit Model(const LaggingDomainParams& p)
      : c(p),
        phi(c.phi.data()),
        w(c.w.data()),
        nd(c.size()),
        period(c.period),
        wrap_hi(c.wrap_hi),
        wrap_lo(c.wrap_lo),
        out_lo(c.period > 0 ? 0.0 : -HUGE_VAL),
        out_hi(c.period > 0 ? c.period : HUGE_VAL) {}
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  // The input step, taken as its shortest equivalent when the input wraps.
  double Delta(double prev, double u) const { return c.Step(prev, u); }
  double Out(double u, double e) const {
    const double o = u - e;
    return o < out_lo ? o + period : (o >= out_hi ? o - period : o);
  }
};

// A log with `stride` between its samples: sample k is y[k * stride].
struct StridedLog {
  const double* y;
  double* out;
  size_t stride;
  double at(size_t k) const { return y[k * stride]; }
};

// The composite clamp map of the steps k in [k0, k1) (k0 >= 1) for every domain:
// d -> clamp(d + a, lo, hi).
void StepMap(const Model& m, const StridedLog& log, size_t k0, size_t k1, double* a, double* lo,
             double* hi) {
  for (size_t i = 0; i < m.nd; ++i) {
    a[i] = 0;
    lo[i] = -HUGE_VAL;
    hi[i] = HUGE_VAL;
  }
  for (size_t k = k0; k < k1; ++k) {
    const double delta = m.Delta(log.at(k - 1), log.at(k));
    for (size_t i = 0; i < m.nd; ++i) {
      const double f = m.phi[i];
      a[i] -= delta;
      lo[i] = std::min(std::max(lo[i] - delta, -f), f);
      hi[i] = std::min(std::max(hi[i] - delta, -f), f);
    }
  }
}

// Advances the state d (after sample k0 - 1) over samples [k0, k1), per sample, without output:
// the lag update of RunScalar.
void AdvanceState(const Model& m, const StridedLog& log, size_t k0, size_t k1, double* d) {
  for (size_t k = k0; k < k1; ++k) {
    const double delta = m.Delta(log.at(k - 1), log.at(k));
    for (size_t i = 0; i < m.nd; ++i) d[i] = std::min(std::max(d[i] - delta, -m.phi[i]), m.phi[i]);
  }
}

// Runs samples [k0, k1) (k0 >= 1) from the state d after sample k0 - 1, per sample.
void RunScalar(const Model& m, const StridedLog& log, size_t k0, size_t k1, double* d) {
  for (size_t k = k0; k < k1; ++k) {
    const double u = log.at(k), delta = m.Delta(log.at(k - 1), u);
    double e = 0;
    for (size_t i = 0; i < m.nd; ++i) {
      const double v = std::min(std::max(d[i] - delta, -m.phi[i]), m.phi[i]);
      d[i] = v;
      e += m.w[i] * v;
    }
    log.out[k * log.stride] = m.Out(u, e);
  }
}

// States at the block starts: block b of every log covers samples [starts[b], starts[b + 1]),
// starts[0] == 1, and the state there is the neutral one (sample 0 has no step). Returns
// d0[(log * nb + b) * nd + i], the state after sample starts[b] - 1.
//
// Most blocks need nothing but a short window before their start: the play forgets its start
// once the input has covered a range of 2 phi, so the window's map collapses (lo == hi, exactly,
// because both bounds saturate at the same clamp, and from there on the bounds take the same
// steps as the per-sample state). The windows grow (256, 1024, ... samples) until they collapse
// or span the whole previous block. A block whose window never collapses (a standstill vibration
// smaller than its lags) takes its state from the previous block's, advanced per sample in one
// sequential pass: the same operations as the per-sample path, so every start state, and with
// it every output, is bit for bit that of CompensateLog.
std::vector<double> StartStates(const Model& m, const std::vector<StridedLog>& logs,
                                const std::vector<size_t>& starts, int threads,
                                std::span<const double> first = {}) {
  const size_t nb = starts.size() - 1, nd = m.nd, jobs = logs.size() * nb;
  std::vector<double> d0(jobs * nd, 0.0);
  // The first block of each log starts from the log's initial lags (empty: neutral).
  if (!first.empty())
    for (size_t l = 0; l < logs.size(); ++l)
      std::copy(first.begin(), first.end(), &d0[l * nb * nd]);
  // Blocks whose window did not collapse; their state follows from the previous block's.
  std::vector<char> open(jobs, 0);
  ParallelFor(jobs, threads, [&](size_t j0, size_t j1) {
    std::vector<double> a(nd), lo(nd), hi(nd);
    for (size_t j = j0; j < j1; ++j) {
      const size_t b = j % nb, s = starts[b];
      if (b == 0) continue;
      const size_t longest = s - starts[b - 1];  // the whole previous block
      for (size_t window = std::min<size_t>(256, longest);;
           window = std::min(4 * window, longest)) {
        const size_t k0 = s - window;
        StepMap(m, logs[j / nb], k0, s, a.data(), lo.data(), hi.data());
        bool collapsed = true;
        for (size_t i = 0; i < nd; ++i) collapsed = collapsed && lo[i] == hi[i];
        if (collapsed) {
          for (size_t i = 0; i < nd; ++i) d0[j * nd + i] = lo[i];
          break;
        }
        if (window == longest) {
          open[j] = 1;
          break;
        }
      }
    }
  });
  for (size_t j = 0; j < jobs; ++j) {  // in order: a block's predecessor comes first
    if (!open[j]) continue;
    const size_t b = j % nb;
    double* d = &d0[j * nd];
    std::copy(d - nd, d, d);
    AdvanceState(m, logs[j / nb], starts[b - 1], starts[b], d);
  }
  return d0;
}

// More domains than this run per sample (their lags would not fit the kernels' arrays).
constexpr size_t kMaxLaneDomains = 64;

// ---------------------------------------------------------------------------------------------
// Lane kernels (GCC vector extensions): 8 lanes, as one vector of 8 doubles (AVX-512), two of 4
// (AVX2) or four of 2 (baseline). Each lane is an independent chain of the recursion; several
// chains side by side hide the latency of subtract-max-min, and wider vectors need fewer
// instructions.

using simd::Load;
using simd::Max;
using simd::Min;
using simd::Splat;
using simd::Store;
using simd::V2;
using simd::V4;
using simd::V8;

// clamp(x, -f, f) for f > 0. On 8 lanes (used only by the AVX-512 kernels) this is one VRANGEPD
// (imm 2: the smaller magnitude of x and f, with the sign of x), the same value bit for bit. It
// is written as inline assembly because the helpers here are not themselves AVX-512 functions.
template <class V>
XMR_ALWAYS_INLINE V Clamp(V x, V f, V nf) {
#if XMR_X86_KERNELS
  if constexpr (sizeof(V) == sizeof(V8)) {
    V r;
    __asm__("vrangepd $2, %2, %1, %0" : "=v"(r) : "v"(x), "v"(f));
    return r;
  }
#endif
  return Min(Max(x, nf), f);
}

// The model in vectors, built once per kernel call (kMax: the domains it holds).
template <class V, int kMax>
struct VModel {
  V period, wrap_hi, wrap_lo, out_lo, out_hi;
  V phi[kMax], w[kMax];
  explicit VModel(const Model& m)
      : period(Splat<V>(m.period)),
        wrap_hi(Splat<V>(m.wrap_hi)),
        wrap_lo(Splat<V>(m.wrap_lo)),
        out_lo(Splat<V>(m.out_lo)),
        out_hi(Splat<V>(m.out_hi)) {
    for (size_t i = 0; i < m.nd; ++i) phi[i] = Splat<V>(m.phi[i]), w[i] = Splat<V>(m.w[i]);
  }
};

// One step of G vectors of lanes: d[i][g] are the lags, u[g] the inputs; y_comp goes to o[g].
// The operations and their order are those of RunScalar.
template <int ND, class V, int G, int kMax>
XMR_ALWAYS_INLINE void StepLanes(const Model& m, const VModel<V, kMax>& vm, V (*d)[G], const V* u,
                                 V* prev, V* o) {
  V delta[G], e[G];
  for (int g = 0; g < G; ++g) {
    const V dl = u[g] - prev[g];
    delta[g] = dl >= vm.wrap_hi ? dl - vm.period : (dl < vm.wrap_lo ? dl + vm.period : dl);
    prev[g] = u[g];
    e[g] = Splat<V>(0.0);
  }
  const size_t n = ND > 0 ? static_cast<size_t>(ND) : m.nd;
  for (size_t i = 0; i < n; ++i) {
    const V f = vm.phi[i], nf = -f, wi = vm.w[i];
    for (int g = 0; g < G; ++g) {
      const V v = Clamp(d[i][g] - delta[g], f, nf);
      d[i][g] = v;
      e[g] = e[g] + wi * v;
    }
  }
  for (int g = 0; g < G; ++g) {
    const V y = u[g] - e[g];
    o[g] = y < vm.out_lo ? y + vm.period : (y >= vm.out_hi ? y - vm.period : y);
  }
}

// 8 blocks of one log side by side. Lane l reads y[l][0 .. len) and writes out[l][..]; prev[l] is
// the sample before y[l][0] and d[i * 8 + l] the lags there (updated). len is a multiple of 4:
// four samples of each lane are loaded at once and transposed in registers.
struct BlockLanes {
  const double* y[8];
  double* out[8];
  double prev[8];
  double* d;  // nd * 8
};

XMR_ALWAYS_INLINE void Transpose(V4& a, V4& b, V4& c, V4& e) {
  const V4 t0 = __builtin_shufflevector(a, b, 0, 4, 2, 6);
  const V4 t1 = __builtin_shufflevector(a, b, 1, 5, 3, 7);
  const V4 t2 = __builtin_shufflevector(c, e, 0, 4, 2, 6);
  const V4 t3 = __builtin_shufflevector(c, e, 1, 5, 3, 7);
  a = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);
  b = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
  c = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);
  e = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
}

// The same on 8 lanes: a 4 x 4 transpose in each half.
XMR_ALWAYS_INLINE void Transpose(V8& a, V8& b, V8& c, V8& e) {
  const V8 t0 = __builtin_shufflevector(a, b, 0, 8, 2, 10, 4, 12, 6, 14);
  const V8 t1 = __builtin_shufflevector(a, b, 1, 9, 3, 11, 5, 13, 7, 15);
  const V8 t2 = __builtin_shufflevector(c, e, 0, 8, 2, 10, 4, 12, 6, 14);
  const V8 t3 = __builtin_shufflevector(c, e, 1, 9, 3, 11, 5, 13, 7, 15);
  a = __builtin_shufflevector(t0, t2, 0, 1, 8, 9, 4, 5, 12, 13);
  b = __builtin_shufflevector(t1, t3, 0, 1, 8, 9, 4, 5, 12, 13);
  c = __builtin_shufflevector(t0, t2, 2, 3, 10, 11, 6, 7, 14, 15);
  e = __builtin_shufflevector(t1, t3, 2, 3, 10, 11, 6, 7, 14, 15);
}

XMR_ALWAYS_INLINE V8 Concat(V4 lo, V4 hi) {
  return __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7);
}

// The 8 lanes as G vectors of V: from two groups of 4 and back.
template <class V>
XMR_ALWAYS_INLINE void Join(const V4* four, V* lanes) {
  if constexpr (sizeof(V) == sizeof(V8)) {
    lanes[0] = __builtin_shufflevector(four[0], four[1], 0, 1, 2, 3, 4, 5, 6, 7);
  } else if constexpr (sizeof(V) == sizeof(V4)) {
    lanes[0] = four[0], lanes[1] = four[1];
  } else {
    for (int h = 0; h < 2; ++h) {
      lanes[2 * h] = __builtin_shufflevector(four[h], four[h], 0, 1);
      lanes[2 * h + 1] = __builtin_shufflevector(four[h], four[h], 2, 3);
    }
  }
}
template <class V>
XMR_ALWAYS_INLINE void Split(const V* lanes, V4* four) {
  if constexpr (sizeof(V) == sizeof(V8)) {
    four[0] = __builtin_shufflevector(lanes[0], lanes[0], 0, 1, 2, 3);
    four[1] = __builtin_shufflevector(lanes[0], lanes[0], 4, 5, 6, 7);
  } else if constexpr (sizeof(V) == sizeof(V4)) {
    four[0] = lanes[0], four[1] = lanes[1];
  } else {
    for (int h = 0; h < 2; ++h)
      four[h] = __builtin_shufflevector(lanes[2 * h], lanes[2 * h + 1], 0, 1, 2, 3);
  }
}

// Eight input and eight output streams are more than the hardware prefetcher keeps up with:
// every other step, each lane's lines about 1 kB ahead are requested.
XMR_ALWAYS_INLINE void Prefetch(const double* const* ys, double* const* os, size_t j) {
  if (j % 8 != 0) return;
  for (int l = 0; l < 8; ++l) {
    __builtin_prefetch(ys[l] + j + 128);
    __builtin_prefetch(os[l] + j + 128, 1);
  }
}

template <class V, int G>
XMR_ALWAYS_INLINE void Finish(const Model& m, const V (*d)[G], const V* prev, BlockLanes& s) {
  for (size_t i = 0; i < m.nd; ++i)
    for (int g = 0; g < G; ++g) Store(s.d + i * 8 + g * (8 / G), d[i][g]);
  for (int g = 0; g < G; ++g) Store(s.prev + g * (8 / G), prev[g]);
}

template <int ND, class V>
XMR_ALWAYS_INLINE void RunBlockLanesN(const Model& m, BlockLanes& s, size_t len) {
  constexpr int G = static_cast<int>(8 * sizeof(double) / sizeof(V));
  constexpr int kMax = ND > 0 ? ND : static_cast<int>(kMaxLaneDomains);
  const VModel<V, kMax> vm(m);
  V d[kMax][G], prev[G];
  for (size_t i = 0; i < m.nd; ++i)
    for (int g = 0; g < G; ++g) d[i][g] = Load<V>(s.d + i * 8 + g * (8 / G));
  for (int g = 0; g < G; ++g) prev[g] = Load<V>(s.prev + g * (8 / G));
  // Local copies: the stores through out must not make the compiler reload the pointers.
  const double* ys[8];
  double* os[8];
  for (int l = 0; l < 8; ++l) ys[l] = s.y[l], os[l] = s.out[l];
  if constexpr (sizeof(V) == sizeof(V8)) {  // one vector holds all 8 lanes
    for (size_t j = 0; j < len; j += 4) {
      Prefetch(ys, os, j);
      // r[l] = lane l's four samples | lane l + 4's, then a 4 x 4 transpose in each half.
      V8 r0 = Concat(Load<V4>(ys[0] + j), Load<V4>(ys[4] + j));
      V8 r1 = Concat(Load<V4>(ys[1] + j), Load<V4>(ys[5] + j));
      V8 r2 = Concat(Load<V4>(ys[2] + j), Load<V4>(ys[6] + j));
      V8 r3 = Concat(Load<V4>(ys[3] + j), Load<V4>(ys[7] + j));
      Transpose(r0, r1, r2, r3);
      V8 u[4] = {r0, r1, r2, r3}, o[4];
      for (int t = 0; t < 4; ++t) StepLanes<ND, V8, 1, kMax>(m, vm, d, &u[t], prev, &o[t]);
      Transpose(o[0], o[1], o[2], o[3]);
      for (int l = 0; l < 4; ++l) {
        Store(os[l] + j, __builtin_shufflevector(o[l], o[l], 0, 1, 2, 3));
        Store(os[l + 4] + j, __builtin_shufflevector(o[l], o[l], 4, 5, 6, 7));
      }
    }
    Finish(m, d, prev, s);
    return;
  }
  for (size_t j = 0; j < len; j += 4) {
    Prefetch(ys, os, j);
    V4 u4[4][2], o4[4][2];  // [sample][group of 4 lanes]
    for (int h = 0; h < 2; ++h) {
      V4 r0 = Load<V4>(ys[4 * h] + j), r1 = Load<V4>(ys[4 * h + 1] + j);
      V4 r2 = Load<V4>(ys[4 * h + 2] + j), r3 = Load<V4>(ys[4 * h + 3] + j);
      Transpose(r0, r1, r2, r3);
      u4[0][h] = r0, u4[1][h] = r1, u4[2][h] = r2, u4[3][h] = r3;
    }
    for (int t = 0; t < 4; ++t) {
      V u[G], o[G];
      Join(u4[t], u);
      StepLanes<ND, V, G, kMax>(m, vm, d, u, prev, o);
      Split(o, o4[t]);
    }
    for (int h = 0; h < 2; ++h) {
      V4 r0 = o4[0][h], r1 = o4[1][h], r2 = o4[2][h], r3 = o4[3][h];
      Transpose(r0, r1, r2, r3);
      Store(os[4 * h] + j, r0), Store(os[4 * h + 1] + j, r1);
      Store(os[4 * h + 2] + j, r2), Store(os[4 * h + 3] + j, r3);
    }
  }
  Finish(m, d, prev, s);
}

// `width` adjacent channels (4 or 8) of an interleaved log (row stride `channels`), samples
// [k0, k1) with k0 >= 1: lane c reads y[k * channels + c0 + c]. d[i * width + c] are the lags
// after sample k0 - 1 (updated).
struct ChannelLanes {
  const double* y;
  double* out;
  size_t channels, c0, k0, k1;
  double* d;
};

template <int ND, class V, int G>
XMR_ALWAYS_INLINE void RunChannelLanesN(const Model& m, const ChannelLanes& s) {
  constexpr int kMax = ND > 0 ? ND : static_cast<int>(kMaxLaneDomains);
  constexpr size_t kWidth = sizeof(V) / sizeof(double), kLanes = kWidth * G;
  const VModel<V, kMax> vm(m);
  V d[kMax][G], prev[G], u[G], o[G];
  for (size_t i = 0; i < m.nd; ++i)
    for (int g = 0; g < G; ++g) d[i][g] = Load<V>(s.d + i * kLanes + kWidth * g);
  // Local copies: the stores through out must not make the compiler reload them.
  const double* y = s.y + s.c0;
  double* out = s.out + s.c0;
  const size_t stride = s.channels, k1 = s.k1;
  for (int g = 0; g < G; ++g) prev[g] = Load<V>(y + (s.k0 - 1) * stride + kWidth * g);
  for (size_t k = s.k0; k < k1; ++k) {
    __builtin_prefetch(y + (k + 24) * stride);
    __builtin_prefetch(out + (k + 24) * stride, 1);
    for (int g = 0; g < G; ++g) u[g] = Load<V>(y + k * stride + kWidth * g);
    StepLanes<ND, V, G, kMax>(m, vm, d, u, prev, o);
    for (int g = 0; g < G; ++g) Store(out + k * stride + kWidth * g, o[g]);
  }
  for (size_t i = 0; i < m.nd; ++i)
    for (int g = 0; g < G; ++g) Store(s.d + i * kLanes + kWidth * g, d[i][g]);
}

// The domain counts with the lags held in registers, and a generic one.
// clang-format off
#define XMR_BY_DOMAINS(CALL)                                                          \
  switch (m.nd) {                                                                     \
    case 1: CALL(1); return;  case 2: CALL(2); return;  case 3: CALL(3); return;      \
    case 4: CALL(4); return;  case 5: CALL(5); return;  case 6: CALL(6); return;      \
    case 7: CALL(7); return;  case 8: CALL(8); return;  default: CALL(0); return;     \
  }
// clang-format on

template <class V>
XMR_ALWAYS_INLINE void BlockKernel(const Model& m, BlockLanes& s, size_t len) {
#define XMR_CALL(N) RunBlockLanesN<N, V>(m, s, len)
  XMR_BY_DOMAINS(XMR_CALL)
#undef XMR_CALL
}

// width 8: one vector of 8 or two of 4; width 4: one of 4.
template <class V>
XMR_ALWAYS_INLINE void ChannelKernel(const Model& m, int width, const ChannelLanes& s) {
  constexpr int kWide = static_cast<int>(sizeof(V8) / sizeof(V));
  constexpr int kNarrow = std::max(1, static_cast<int>(sizeof(V4) / sizeof(V)));
  using VN = std::conditional_t<sizeof(V) == sizeof(V8), V4, V>;
#define XMR_CALL(N) \
  width == 8 ? RunChannelLanesN<N, V, kWide>(m, s) : RunChannelLanesN<N, VN, kNarrow>(m, s)
  XMR_BY_DOMAINS(XMR_CALL)
#undef XMR_CALL
}
#undef XMR_BY_DOMAINS

// One build of the kernels per instruction set; the baseline one is plain C++ (SSE2 on x86-64).
void BlockBaseline(const Model& m, BlockLanes& s, size_t len) { BlockKernel<V2>(m, s, len); }
void ChannelBaseline(const Model& m, int width, const ChannelLanes& s) {
  ChannelKernel<V2>(m, width, s);
}
#if XMR_X86_KERNELS
__attribute__((target("arch=x86-64-v3"))) void BlockAvx2(const Model& m, BlockLanes& s,
                                                         size_t len) {
  BlockKernel<V4>(m, s, len);
}
__attribute__((target("arch=x86-64-v3"))) void ChannelAvx2(const Model& m, int width,
                                                           const ChannelLanes& s) {
  ChannelKernel<V4>(m, width, s);
}
__attribute__((target("arch=x86-64-v4"))) void BlockAvx512(const Model& m, BlockLanes& s,
                                                           size_t len) {
  BlockKernel<V8>(m, s, len);
}
__attribute__((target("arch=x86-64-v4"))) void ChannelAvx512(const Model& m, int width,
                                                             const ChannelLanes& s) {
  ChannelKernel<V8>(m, width, s);
}
#endif

LaneKernels Supported(LaneKernels want) { return SupportedSimd(want); }

struct Kernels {
  void (*block)(const Model&, BlockLanes&, size_t);
  void (*channel)(const Model&, int, const ChannelLanes&);
};

Kernels Pick(LaneKernels want) {
  switch (Supported(want)) {
#if XMR_X86_KERNELS
    case LaneKernels::kAvx512:
      return {BlockAvx512, ChannelAvx512};
    case LaneKernels::kAvx2:
      return {BlockAvx2, ChannelAvx2};
#endif
    default:
      return {BlockBaseline, ChannelBaseline};
  }
}

LaggingDomainParams Checked(const LaggingDomainParams& params, CompensationMode mode) {
  LaggingDomainParams p = mode == CompensationMode::kInverse ? InverseOf(params) : params;
  std::string why;
  if (!p.IsValid(&why)) throw std::invalid_argument("Lagging-domain parameters: " + why);
  return p;
}

}  // namespace

LaneKernels SupportedLaneKernels(LaneKernels want) { return Supported(want); }

void CompensateLogBlocked(const LaggingDomainParams& params, CompensationMode mode,
                          std::span<const double> y, std::span<double> y_comp, int threads,
                          size_t block, LaneKernels kernels, InitialState start) {
  XMR_ASSERT(y_comp.size() == y.size());  // the caller sizes the output
  if (y.empty()) return;
  if (!params.modulation.empty()) {  // the lane kernels have no position model: per sample
    CompensateLog(params, mode, y, y_comp, {}, start);
    return;
  }
  const LaggingDomainParams p = Checked(params, mode);
  const Model m(p);
  const Kernels kernel = Pick(kernels);
  const size_t n = y.size(), nd = m.nd, t = static_cast<size_t>(std::max(1, threads));
  const bool lanes = nd <= kMaxLaneDomains;
  const std::vector<double> first = InitialLags(m.c.phi, start);
  double e0 = 0;  // the first sample takes no step: its estimate is the initial lags'
  for (size_t i = 0; i < nd; ++i) e0 += m.w[i] * first[i];
  y_comp[0] = m.Out(y[0], e0);
  if (n == 1) return;
  // Blocks over samples [1, n). By default their count is a multiple of 8 lanes x threads, so
  // every thread runs whole groups of 8.
  size_t nb;
  if (block == 0) {
    const size_t unit = 8 * t, target = 131072;
    nb = unit * std::max<size_t>(1, (n - 1 + unit * target / 2) / (unit * target));
    if ((n - 1) / nb < 64) nb = std::max<size_t>(1, (n - 1) / 64);  // short logs: fewer blocks
  } else {
    nb = (n - 1 + block - 1) / block;
  }
  std::vector<size_t> starts(nb + 1);
  for (size_t b = 0; b <= nb; ++b) starts[b] = 1 + (n - 1) * b / nb;
  const StridedLog log{y.data(), y_comp.data(), 1};
  std::vector<double> d0 = StartStates(m, {log}, starts, threads, first);

  ParallelFor(nb, threads, [&](size_t b0, size_t b1) {
    std::vector<double> lanes_d(nd * 8), dl(nd);
    size_t b = b0;
    for (; lanes && b + 8 <= b1; b += 8) {
      BlockLanes s{};
      size_t len = SIZE_MAX;
      for (size_t l = 0; l < 8; ++l) {
        s.y[l] = y.data() + starts[b + l];
        s.out[l] = y_comp.data() + starts[b + l];
        s.prev[l] = y[starts[b + l] - 1];
        for (size_t i = 0; i < nd; ++i) lanes_d[i * 8 + l] = d0[(b + l) * nd + i];
        len = std::min(len, starts[b + l + 1] - starts[b + l]);
      }
      s.d = lanes_d.data();
      len -= len % 4;
      kernel.block(m, s, len);
      for (size_t l = 0; l < 8; ++l) {  // each block's remainder, per sample
        for (size_t i = 0; i < nd; ++i) dl[i] = lanes_d[i * 8 + l];
        RunScalar(m, log, starts[b + l] + len, starts[b + l + 1], dl.data());
      }
    }
    for (; b < b1; ++b) RunScalar(m, log, starts[b], starts[b + 1], &d0[b * nd]);
  });
}

void CompensateLogAuto(const LaggingDomainParams& params, CompensationMode mode,
                       std::span<const double> y, std::span<double> y_comp, int threads,
                       size_t min_batch_samples, InitialState start) {
  if (y.size() < min_batch_samples)
    CompensateLog(params, mode, y, y_comp, {}, start);
  else
    CompensateLogBlocked(params, mode, y, y_comp, threads, 0, LaneKernels::kAvx512, start);
}

void CompensateChannels(const LaggingDomainParams& params, CompensationMode mode,
                        std::span<const double> y, size_t channels, std::span<double> y_comp,
                        int threads, LaneKernels kernels) {
  if (channels == 0 || y.size() % channels != 0)
    throw std::invalid_argument(
        "CompensateChannels: y must hold a whole number of samples of every channel");
  XMR_ASSERT(y_comp.size() == y.size());  // the caller sizes the output
  if (channels == 1) return CompensateLogBlocked(params, mode, y, y_comp, threads, 0, kernels);
  if (!params.modulation.empty()) {  // the lane kernels have no position model: per channel
    std::vector<double> in(y.size() / channels), out(in.size());
    for (size_t c = 0; c < channels; ++c) {
      for (size_t k = 0; k < in.size(); ++k) in[k] = y[k * channels + c];
      CompensateLog(params, mode, in, out, {});
      for (size_t k = 0; k < in.size(); ++k) y_comp[k * channels + c] = out[k];
    }
    return;
  }
  const LaggingDomainParams p = Checked(params, mode);
  const Model m(p);
  const Kernels kernel = Pick(kernels);
  const size_t n = y.size() / channels, nd = m.nd;
  const bool lanes = nd <= kMaxLaneDomains;
  if (n == 0) return;
  for (size_t c = 0; c < channels; ++c) y_comp[c] = m.Out(y[c], 0.0);
  if (n == 1) return;
  // Threads split time, not channels: neighbouring channels share cache lines. Each thread's
  // range starts from states found as in the blocked path.
  const size_t nr = std::min<size_t>(static_cast<size_t>(std::max(1, threads)), n - 1);
  std::vector<size_t> starts(nr + 1);
  for (size_t r = 0; r <= nr; ++r) starts[r] = 1 + (n - 1) * r / nr;
  std::vector<StridedLog> logs;
  for (size_t c = 0; c < channels; ++c) logs.push_back({y.data() + c, y_comp.data() + c, channels});
  const std::vector<double> d0 = StartStates(m, logs, starts, threads);

  // Channel groups: 8 lanes, then 4, then single channels per sample.
  struct Group {
    size_t c0, width;
  };
  std::vector<Group> groups;
  size_t c_rest = 0;
  for (const size_t width : {size_t{8}, size_t{4}})
    for (; lanes && c_rest + width <= channels; c_rest += width) groups.push_back({c_rest, width});
  for (; c_rest < channels; ++c_rest) groups.push_back({c_rest, 1});
  // Each range runs in chunks of rows, every group in turn, so that the rows a chunk touches are
  // still in cache for the next group.
  constexpr size_t kChunk = 256;
  ParallelFor(nr, threads, [&](size_t r0, size_t r1) {
    std::vector<double> d(groups.size() * nd * 8);
    for (size_t r = r0; r < r1; ++r) {
      for (size_t g = 0; g < groups.size(); ++g)
        for (size_t l = 0; l < groups[g].width; ++l)
          for (size_t i = 0; i < nd; ++i)
            d[g * nd * 8 + i * groups[g].width + l] = d0[((groups[g].c0 + l) * nr + r) * nd + i];
      for (size_t k0 = starts[r]; k0 < starts[r + 1]; k0 += kChunk) {
        const size_t k1 = std::min(starts[r + 1], k0 + kChunk);
        for (size_t g = 0; g < groups.size(); ++g) {
          double* dg = &d[g * nd * 8];
          if (groups[g].width == 1)
            RunScalar(m, logs[groups[g].c0], k0, k1, dg);
          else
            kernel.channel(m, static_cast<int>(groups[g].width),
                           {y.data(), y_comp.data(), channels, groups[g].c0, k0, k1, dg});
        }
      }
    }
  });
}

}  // namespace xmr::compensator
