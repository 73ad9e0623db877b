#pragma once
// The SIMD lane kernels' shared pieces: the instruction-set levels a kernel is built for, the
// run-time pick, and GCC vector types with the helpers the kernels use. A kernel is written once
// as a template over the vector type and instantiated in functions built for each level
// (__attribute__((target))). Files holding kernels are compiled with -ffp-contract=off: every
// level then evaluates the same IEEE operations in the same order, so results do not depend on
// the machine or on the level picked.

#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define XMR_X86_KERNELS 1
#else
#define XMR_X86_KERNELS 0
#endif
#define XMR_ALWAYS_INLINE inline __attribute__((always_inline))

namespace xmr {

// At most the level asked for, else the widest the processor has below it (AVX-512, then AVX2,
// then the portable baseline build, SSE2 on x86-64). Every level gives bit-identical results;
// the narrower ones exist for comparison and tests.
enum class SimdLevel { kBaseline, kAvx2, kAvx512 };

// What `want` resolves to on this processor.
inline SimdLevel SupportedSimd(SimdLevel want) {
#if XMR_X86_KERNELS
  if (want == SimdLevel::kAvx512 && !__builtin_cpu_supports("x86-64-v4")) want = SimdLevel::kAvx2;
  if (want == SimdLevel::kAvx2 && !__builtin_cpu_supports("x86-64-v3")) want = SimdLevel::kBaseline;
  return want;
#else
  (void)want;
  return SimdLevel::kBaseline;
#endif
}

inline const char* ToString(SimdLevel l) {
  return l == SimdLevel::kAvx512 ? "avx512" : (l == SimdLevel::kAvx2 ? "avx2" : "baseline");
}

namespace simd {

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
typedef double V2 __attribute__((vector_size(16)));  // the baseline build's registers (SSE2)
typedef double V4 __attribute__((vector_size(32)));
typedef double V8 __attribute__((vector_size(64)));

template <class V>
constexpr int kLanes = static_cast<int>(sizeof(V) / sizeof(double));

template <class V>
XMR_ALWAYS_INLINE V Load(const double* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class V>
XMR_ALWAYS_INLINE void Store(double* p, V v) {
  std::memcpy(p, &v, sizeof v);
}
template <class V>
XMR_ALWAYS_INLINE V Splat(double x) {
  if constexpr (sizeof(V) == sizeof(V8))
    return V{x, x, x, x, x, x, x, x};
  else if constexpr (sizeof(V) == sizeof(V4))
    return V{x, x, x, x};
  else
    return V{x, x};
}
// Same selects as std::max / std::min (and as a scalar path).
template <class V>
XMR_ALWAYS_INLINE V Max(V a, V b) {
  return a < b ? b : a;
}
template <class V>
XMR_ALWAYS_INLINE V Min(V a, V b) {
  return b < a ? b : a;
}
// Whether any lane of a comparison mask is set.
template <class M>
XMR_ALWAYS_INLINE bool Any(M m) {
  constexpr int n = static_cast<int>(sizeof(M) / sizeof(m[0]));
  bool any = false;
  for (int i = 0; i < n; ++i) any = any || m[i] != 0;
  return any;
}
#pragma GCC diagnostic pop

}  // namespace simd
}  // namespace xmr
