/* Freestanding Lagging-domain compensator for firmware: plain C99, header-only, usable from C and
 * C++. No heap, no exceptions, no RTTI, no libc beyond <stdint.h>.
 *
 * Each domain keeps its relative lag d_i = D_i - u (Domajnko & Krizaj 2018, eq. 1 in the form
 *   d_i = clamp(d_i - du, -phi_i, +phi_i)),
 * the error estimate is e = sum_i w_i d_i (eq. 2), and the output is y_comp = y - e(y). This is the
 * host library's kernel (compensator/lagging_domain.h) line for line; tests check that the float
 * core gives the host's float results bit for bit.
 *
 * Three number formats:
 *  - f32: angles in [0, period) as float.
 *  - q32: binary angles, one period = 2^32 (uint32_t), so the wrap is free: du = (int32_t)(y -
 * prev). Lags in the same unit (int32_t), weights Q31 (w * 2^31); needs sum |w_i| < 2.
 *  - q16: binary angles, one period = 2^16 (uint16_t); lags int32_t, weights Q15.
 */
#ifndef XMR_LAGGING_DOMAIN_CORE_H_
#define XMR_LAGGING_DOMAIN_CORE_H_

#include <stdint.h>

#ifndef XMR_LD_MAX_DOMAINS
#define XMR_LD_MAX_DOMAINS 16
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- float ---------------------------------------------------------------------------- */
typedef struct {
  int32_t n;
  float period, half_period; /* [unit]; 0 = no wrapping */
  float phi[XMR_LD_MAX_DOMAINS], w[XMR_LD_MAX_DOMAINS], d[XMR_LD_MAX_DOMAINS];
  float prev;
  const float* mod; /* position model: g over mod_cells cells of the period, or 0 */
  int32_t mod_cells;
} xmr_ld_f32;

/* Returns 0, or -1 when n is outside 1..XMR_LD_MAX_DOMAINS. The state starts neutral at 0. */
static inline int xmr_ld_f32_init(xmr_ld_f32* m, int32_t n, const float* phi, const float* w,
                                  float period) {
  int32_t i;
  if (n < 1 || n > XMR_LD_MAX_DOMAINS) return -1;
  m->n = n;
  m->period = period;
  m->half_period = period / 2.0f;
  for (i = 0; i < n; ++i) {
    m->phi[i] = phi[i];
    m->w[i] = w[i];
    m->d[i] = 0.0f;
  }
  m->prev = 0.0f;
  m->mod = 0;
  m->mod_cells = 0;
  return 0;
}

/* Position model: e is scaled by table[cell(u)], cell = floor(u / period * cells) within the
 * period. `cells` is a power of two, 2..4096; the table stays owned by the caller. Returns 0, or
 * -1 for a bad size or a model without a period. */
static inline int xmr_ld_f32_set_modulation(xmr_ld_f32* m, const float* table, int32_t cells) {
  if (!(m->period > 0.0f) || cells < 2 || cells > 4096 || (cells & (cells - 1)) != 0) return -1;
  m->mod = table;
  m->mod_cells = cells;
  return 0;
}

/* Neutral start at output y0 (D_i = y0). */
static inline void xmr_ld_f32_reset(xmr_ld_f32* m, float y0) {
  int32_t i;
  for (i = 0; i < m->n; ++i) m->d[i] = 0.0f;
  m->prev = y0;
}

/* A start at output y0 whose previous motion is known: dir > 0, the sensor arrived moving up
 * (every lag saturated at -phi_i); dir < 0, moving down (+phi_i); 0, neutral. The host's
 * InitialState (compensator/lagging_domain.h). */
static inline void xmr_ld_f32_reset_moving(xmr_ld_f32* m, float y0, int32_t dir) {
  int32_t i;
  for (i = 0; i < m->n; ++i) m->d[i] = dir > 0 ? -m->phi[i] : (dir < 0 ? m->phi[i] : 0.0f);
  m->prev = y0;
}

/* Advances to input u and returns e(u). */
static inline float xmr_ld_f32_update(xmr_ld_f32* m, float u) {
  float delta = u - m->prev, e = 0.0f;
  int32_t i;
  if (m->period > 0.0f) {
    if (delta >= m->half_period)
      delta -= m->period;
    else if (delta < -m->half_period)
      delta += m->period;
  }
  m->prev = u;
  for (i = 0; i < m->n; ++i) {
    float di = m->d[i] - delta;
    di = di < -m->phi[i] ? -m->phi[i] : di;
    di = di > m->phi[i] ? m->phi[i] : di;
    m->d[i] = di;
    e += m->w[i] * di;
  }
  if (m->mod) { /* the host's expression, so that the same cell is picked */
    const float t = u / m->period * (float)m->mod_cells;
    int32_t j = (int32_t)t;
    if (t < 0.0f && (float)j != t) --j;
    j %= m->mod_cells;
    if (j < 0) j += m->mod_cells;
    e *= m->mod[j];
  }
  return e;
}

/* y_comp = y - e(y), wrapped into [0, period). */
static inline float xmr_ld_f32_compensate(xmr_ld_f32* m, float y) {
  float out = y - xmr_ld_f32_update(m, y);
  if (m->period > 0.0f) {
    if (out < 0.0f)
      out += m->period;
    else if (out >= m->period)
      out -= m->period;
  }
  return out;
}

/* ---- q32: binary angles, period 2^32 ---------------------------------------------------- */
typedef struct {
  int32_t n;
  int32_t phi[XMR_LD_MAX_DOMAINS];   /* [2^-32 period], 0 < phi < 2^31 */
  int32_t w_q31[XMR_LD_MAX_DOMAINS]; /* w * 2^31 */
  int32_t d[XMR_LD_MAX_DOMAINS];
  uint32_t prev;
  const int32_t* mod_q27; /* position model: g * 2^27 per cell, or 0 */
  int32_t mod_shift;      /* cell = y >> mod_shift (32 - log2 cells) */
} xmr_ld_q32;

static inline int xmr_ld_q32_init(xmr_ld_q32* m, int32_t n, const int32_t* phi,
                                  const int32_t* w_q31) {
  int32_t i;
  if (n < 1 || n > XMR_LD_MAX_DOMAINS) return -1;
  m->n = n;
  for (i = 0; i < n; ++i) {
    m->phi[i] = phi[i];
    m->w_q31[i] = w_q31[i];
    m->d[i] = 0;
  }
  m->prev = 0u;
  m->mod_q27 = 0;
  m->mod_shift = 32;
  return 0;
}

/* Position model: the correction is scaled by table_q27[y >> (32 - log2 cells)] / 2^27 (g < 16).
 * `cells` a power of two, 2..4096; returns 0, or -1 for a bad size. */
static inline int xmr_ld_q32_set_modulation(xmr_ld_q32* m, const int32_t* table_q27,
                                            int32_t cells) {
  int32_t bits = 0;
  if (cells < 2 || cells > 4096 || (cells & (cells - 1)) != 0) return -1;
  while ((1 << bits) < cells) ++bits;
  m->mod_q27 = table_q27;
  m->mod_shift = 32 - bits;
  return 0;
}

static inline void xmr_ld_q32_reset(xmr_ld_q32* m, uint32_t y0) {
  int32_t i;
  for (i = 0; i < m->n; ++i) m->d[i] = 0;
  m->prev = y0;
}

/* As xmr_ld_f32_reset_moving. */
static inline void xmr_ld_q32_reset_moving(xmr_ld_q32* m, uint32_t y0, int32_t dir) {
  int32_t i;
  for (i = 0; i < m->n; ++i) m->d[i] = dir > 0 ? -m->phi[i] : (dir < 0 ? m->phi[i] : 0);
  m->prev = y0;
}

static inline uint32_t xmr_ld_q32_compensate(xmr_ld_q32* m, uint32_t y) {
  const int32_t delta = (int32_t)(y - m->prev); /* the wrap, for free */
  int64_t acc = 0;
  int32_t i;
  m->prev = y;
  for (i = 0; i < m->n; ++i) {
    int64_t di = (int64_t)m->d[i] - delta;
    if (di < -(int64_t)m->phi[i]) di = -(int64_t)m->phi[i];
    if (di > (int64_t)m->phi[i]) di = (int64_t)m->phi[i];
    m->d[i] = (int32_t)di;
    acc += (int64_t)m->w_q31[i] * di;
  }
  {
    int32_t e = (int32_t)((acc + ((int64_t)1 << 30)) >> 31); /* rounded Q31 product */
    if (m->mod_q27)
      e = (int32_t)(((int64_t)e * m->mod_q27[y >> m->mod_shift] + ((int64_t)1 << 26)) >> 27);
    return y - (uint32_t)e;
  }
}

/* ---- scheduled parameters: K sets at ascending values s_k of a scheduling variable -------- */
/* Between neighbours, at t = (s - s_k) / (s_k+1 - s_k): phi_i and w_i interpolated linearly;
 * outside [s_0, s_K-1] the end set. When s changes, each lag is clamped to its new +-phi_i, so
 * the states carry over (compensator/schedule.h, whose linear rule this is line for line). The
 * tables stay owned by the caller: s[k], phi[k * n + i], w[k * n + i]. */
#ifndef XMR_LD_MAX_SETS
#define XMR_LD_MAX_SETS 64
#endif

typedef struct {
  xmr_ld_f32 m; /* the model at the current s */
  int32_t k;
  const float *s, *phi, *w;
  float s_now;
  int32_t valid; /* s_now set */
} xmr_ld_sched_f32;

/* Returns 0, or -1 for n outside 1..XMR_LD_MAX_DOMAINS, k outside 2..XMR_LD_MAX_SETS or values
 * that do not ascend strictly. */
static inline int xmr_ld_sched_f32_init(xmr_ld_sched_f32* m, int32_t n, int32_t k, const float* s,
                                        const float* phi, const float* w, float period) {
  int32_t j;
  if (k < 2 || k > XMR_LD_MAX_SETS) return -1;
  for (j = 1; j < k; ++j)
    if (!(s[j] > s[j - 1])) return -1;
  if (xmr_ld_f32_init(&m->m, n, phi, w, period) != 0) return -1;
  m->k = k;
  m->s = s;
  m->phi = phi;
  m->w = w;
  m->s_now = s[0];
  m->valid = 1;
  return 0;
}

/* Moves the model to s: interpolated lags and weights, each lag clamped to its new phi_i. */
static inline void xmr_ld_sched_f32_set(xmr_ld_sched_f32* m, float s) {
  const int32_t n = m->m.n;
  int32_t i, j = 0;
  if (m->valid && s == m->s_now) return;
  m->s_now = s;
  m->valid = 1;
  if (!(s > m->s[0]) || !(s < m->s[m->k - 1])) {
    const int32_t e = !(s > m->s[0]) ? 0 : m->k - 1;
    for (i = 0; i < n; ++i) {
      m->m.phi[i] = m->phi[e * n + i];
      m->m.w[i] = m->w[e * n + i];
    }
  } else {
    float t;
    while (!(s < m->s[j + 1])) ++j;
    t = (s - m->s[j]) / (m->s[j + 1] - m->s[j]);
    for (i = 0; i < n; ++i) {
      const float pa = m->phi[j * n + i], pb = m->phi[(j + 1) * n + i];
      const float wa = m->w[j * n + i], wb = m->w[(j + 1) * n + i];
      m->m.phi[i] = pa + t * (pb - pa);
      m->m.w[i] = wa + t * (wb - wa);
    }
  }
  for (i = 0; i < n; ++i) {
    float di = m->m.d[i];
    di = di < -m->m.phi[i] ? -m->m.phi[i] : di;
    di = di > m->m.phi[i] ? m->m.phi[i] : di;
    m->m.d[i] = di;
  }
}

/* Neutral start at output y0 with the scheduling variable at s0. */
static inline void xmr_ld_sched_f32_reset(xmr_ld_sched_f32* m, float y0, float s0) {
  xmr_ld_f32_reset(&m->m, y0);
  m->valid = 0;
  xmr_ld_sched_f32_set(m, s0);
}

static inline float xmr_ld_sched_f32_compensate(xmr_ld_sched_f32* m, float y, float s) {
  xmr_ld_sched_f32_set(m, s);
  return xmr_ld_f32_compensate(&m->m, y);
}

/* q32: s as int32 in the exported unit (export-c states it), t in Q16. */
typedef struct {
  xmr_ld_q32 m;
  int32_t k;
  const int32_t *s, *phi, *w_q31;
  int32_t s_now, valid;
} xmr_ld_sched_q32;

static inline int xmr_ld_sched_q32_init(xmr_ld_sched_q32* m, int32_t n, int32_t k, const int32_t* s,
                                        const int32_t* phi, const int32_t* w_q31) {
  int32_t j;
  if (k < 2 || k > XMR_LD_MAX_SETS) return -1;
  for (j = 1; j < k; ++j)
    if (!(s[j] > s[j - 1])) return -1;
  if (xmr_ld_q32_init(&m->m, n, phi, w_q31) != 0) return -1;
  m->k = k;
  m->s = s;
  m->phi = phi;
  m->w_q31 = w_q31;
  m->s_now = s[0];
  m->valid = 1;
  return 0;
}

static inline void xmr_ld_sched_q32_set(xmr_ld_sched_q32* m, int32_t s) {
  const int32_t n = m->m.n;
  int32_t i, j = 0;
  if (m->valid && s == m->s_now) return;
  m->s_now = s;
  m->valid = 1;
  if (s <= m->s[0] || s >= m->s[m->k - 1]) {
    const int32_t e = s <= m->s[0] ? 0 : m->k - 1;
    for (i = 0; i < n; ++i) {
      m->m.phi[i] = m->phi[e * n + i];
      m->m.w_q31[i] = m->w_q31[e * n + i];
    }
  } else {
    int64_t t; /* Q16, 0..65536 */
    while (s >= m->s[j + 1]) ++j;
    t = (((int64_t)s - m->s[j]) * 65536) / ((int64_t)m->s[j + 1] - m->s[j]);
    for (i = 0; i < n; ++i) {
      const int64_t pa = m->phi[j * n + i], pb = m->phi[(j + 1) * n + i];
      const int64_t wa = m->w_q31[j * n + i], wb = m->w_q31[(j + 1) * n + i];
      m->m.phi[i] = (int32_t)(pa + (((pb - pa) * t + 32768) >> 16));
      m->m.w_q31[i] = (int32_t)(wa + (((wb - wa) * t + 32768) >> 16));
    }
  }
  for (i = 0; i < n; ++i) {
    if (m->m.d[i] < -m->m.phi[i]) m->m.d[i] = -m->m.phi[i];
    if (m->m.d[i] > m->m.phi[i]) m->m.d[i] = m->m.phi[i];
  }
}

static inline void xmr_ld_sched_q32_reset(xmr_ld_sched_q32* m, uint32_t y0, int32_t s0) {
  xmr_ld_q32_reset(&m->m, y0);
  m->valid = 0;
  xmr_ld_sched_q32_set(m, s0);
}

static inline uint32_t xmr_ld_sched_q32_compensate(xmr_ld_sched_q32* m, uint32_t y, int32_t s) {
  xmr_ld_sched_q32_set(m, s);
  return xmr_ld_q32_compensate(&m->m, y);
}

/* ---- q16: binary angles, period 2^16 ---------------------------------------------------- */
typedef struct {
  int32_t n;
  int32_t phi[XMR_LD_MAX_DOMAINS];   /* [2^-16 period], 0 < phi < 2^15 */
  int32_t w_q15[XMR_LD_MAX_DOMAINS]; /* w * 2^15 */
  int32_t d[XMR_LD_MAX_DOMAINS];
  uint16_t prev;
} xmr_ld_q16;

static inline int xmr_ld_q16_init(xmr_ld_q16* m, int32_t n, const int32_t* phi,
                                  const int32_t* w_q15) {
  int32_t i;
  if (n < 1 || n > XMR_LD_MAX_DOMAINS) return -1;
  m->n = n;
  for (i = 0; i < n; ++i) {
    m->phi[i] = phi[i];
    m->w_q15[i] = w_q15[i];
    m->d[i] = 0;
  }
  m->prev = 0u;
  return 0;
}

static inline void xmr_ld_q16_reset(xmr_ld_q16* m, uint16_t y0) {
  int32_t i;
  for (i = 0; i < m->n; ++i) m->d[i] = 0;
  m->prev = y0;
}

/* As xmr_ld_f32_reset_moving. */
static inline void xmr_ld_q16_reset_moving(xmr_ld_q16* m, uint16_t y0, int32_t dir) {
  int32_t i;
  for (i = 0; i < m->n; ++i) m->d[i] = dir > 0 ? -m->phi[i] : (dir < 0 ? m->phi[i] : 0);
  m->prev = y0;
}

static inline uint16_t xmr_ld_q16_compensate(xmr_ld_q16* m, uint16_t y) {
  const int32_t delta = (int16_t)(uint16_t)(y - m->prev);
  int32_t acc = 0, i;
  m->prev = y;
  for (i = 0; i < m->n; ++i) {
    int32_t di = m->d[i] - delta;
    if (di < -m->phi[i]) di = -m->phi[i];
    if (di > m->phi[i]) di = m->phi[i];
    m->d[i] = di;
    acc += m->w_q15[i] * di; /* |w| < 2, |d| < 2^15: < 2^31 for sum |w| < 2 */
  }
  return (uint16_t)(y - (uint16_t)(int16_t)((acc + (1 << 14)) >> 15));
}

/* ---- binary angles from and to the unit of a log ---------------------------------------- */
/* A reading in the log's unit (electrical degrees: period 360) as the q32 and q16 cores take it:
 * wrapped into [0, period), then rounded to the nearest of 2^32 (2^16) steps per period (a value
 * that rounds to the full period wraps to 0). Plain arithmetic, no libm; period > 0, |angle|
 * below 2^52 periods. */
static inline uint32_t xmr_ld_angle_to_q32(double angle, double period) {
  double f = angle / period, r;
  f -= (double)(int64_t)f; /* the fraction, in (-1, 1) */
  if (f < 0) f += 1.0;     /* [0, 1] */
  r = f * 4294967296.0 + 0.5;
  return r >= 4294967296.0 ? 0u : (uint32_t)r;
}
static inline uint16_t xmr_ld_angle_to_q16(double angle, double period) {
  return (uint16_t)((xmr_ld_angle_to_q32(angle, period) + 0x8000u) >> 16);
}
static inline uint32_t xmr_ld_deg_to_q32(double deg) { return xmr_ld_angle_to_q32(deg, 360.0); }
static inline uint16_t xmr_ld_deg_to_q16(double deg) { return xmr_ld_angle_to_q16(deg, 360.0); }
/* Back to the unit, in [0, period): the compensated output for the rest of the firmware. */
static inline double xmr_ld_q32_to_angle(uint32_t q, double period) {
  return (double)q * (period / 4294967296.0);
}
static inline double xmr_ld_q16_to_angle(uint16_t q, double period) {
  return (double)q * (period / 65536.0);
}
static inline double xmr_ld_q32_to_deg(uint32_t q) { return xmr_ld_q32_to_angle(q, 360.0); }
static inline double xmr_ld_q16_to_deg(uint16_t q) { return xmr_ld_q16_to_angle(q, 360.0); }

#ifdef __cplusplus
}
#endif

#endif /* XMR_LAGGING_DOMAIN_CORE_H_ */
