/* A tiny firmware-style program: the generated parameter header, the freestanding core, and a
 * recorded trajectory whose host results it must reproduce. Built for the host (C99) and for a
 * Cortex-M4F (arm-none-eabi, run under qemu-system-arm on mps2-an386 with semihosting). */
#include <stdint.h>

#include "firmware_vectors.h"
#include "firmware_vectors_pos.h"
#include "firmware_vectors_sched.h"
#include "lagging_domain_params.h"           /* float */
#include "lagging_domain_params_pos.h"       /* the position model, float */
#include "lagging_domain_params_pos_q32.h"   /* the position model, q32 */
#include "lagging_domain_params_q32.h"       /* q32, prefixed */
#include "lagging_domain_params_sched.h"     /* a scheduled model, float */
#include "lagging_domain_params_sched_q32.h" /* a scheduled model, q32 */
#include "xmrsim/compensator/lagging_domain_core.h"

#ifdef XMR_FW_SEMIHOSTING
static int semihost(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}
static void emit(const char* s) { semihost(0x04, s); }
static void finish(int ok) {
  /* SYS_EXIT: ADP_Stopped_ApplicationExit ends qemu with status 0, RunTimeError with 1. */
  semihost(0x18, ok ? (const void*)0x20026u : (const void*)0x20023u);
  for (;;) {
  }
}
#else
#include <stdio.h>
#include <stdlib.h>
static void emit(const char* s) { fputs(s, stdout); }
static void finish(int ok) { exit(ok ? 0 : 1); }
#endif

static char* put_u32(char* p, uint32_t v) {
  char tmp[12];
  int n = 0;
  do {
    tmp[n++] = (char)('0' + v % 10u);
    v /= 10u;
  } while (v);
  while (n) *p++ = tmp[--n];
  return p;
}

/* One compensation step of the N = 5 model, not inlined, for the disassembly. */
__attribute__((noinline)) float xmr_fw_step(xmr_ld_f32* m, float y) {
  return xmr_ld_f32_compensate(m, y);
}
__attribute__((noinline)) uint32_t xmr_fw_step_q32(xmr_ld_q32* m, uint32_t y) {
  return xmr_ld_q32_compensate(m, y);
}

static char* put_text(char* p, const char* s) {
  while (*s) *p++ = *s++;
  return p;
}

/* One line per check; 1 when float is the host's bit for bit and q32 within 1e-4 of the period. */
static int report(const char* label, uint32_t n, uint32_t float_mismatch, uint32_t q32_worst) {
  char line[128], *p;
  p = put_text(line, label);
  p = put_u32(p, n);
  p = put_text(p, " samples; float results differing from the host: ");
  p = put_u32(p, float_mismatch);
  p = put_text(p, "; q32 worst error ");
  p = put_u32(p, q32_worst);
  p = put_text(p, " / 2^32 period\n");
  *p = 0;
  emit(line);
  return float_mismatch == 0 && q32_worst < 429497u;
}

/* Runs a recorded trajectory through both formats; prints one line; returns 1 when float is the
 * host's bit for bit and q32 within 1e-4 of the period. */
static int check(const char* label, xmr_ld_f32* mf, xmr_ld_q32* mq, uint32_t n, const float* y,
                 const float* expected_f32, const uint32_t* y_q32, const uint32_t* expected_q32) {
  uint32_t k, float_mismatch = 0, q32_worst = 0;
  xmr_ld_f32_reset(mf, y[0]);
  xmr_ld_q32_reset(mq, y_q32[0]);
  for (k = 0; k < n; ++k) {
    const float out = xmr_fw_step(mf, y[k]);
    const uint32_t oq = xmr_fw_step_q32(mq, y_q32[k]);
    const int32_t dq = (int32_t)(oq - expected_q32[k]);
    const uint32_t adq = (uint32_t)(dq < 0 ? -dq : dq);
    if (out != expected_f32[k]) ++float_mismatch;
    if (adq > q32_worst) q32_worst = adq;
  }
  return report(label, n, float_mismatch, q32_worst);
}

/* The scheduled model: the schedule moves every sample (the field channel of a head with
 * runout), over the calibrated range and beyond it. */
__attribute__((noinline)) float xmr_fw_sched_step(xmr_ld_sched_f32* m, float y, float s) {
  return xmr_ld_sched_f32_compensate(m, y, s);
}
static int check_sched(void) {
  static xmr_ld_sched_f32 mf;
  static xmr_ld_sched_q32 mq;
  uint32_t k, float_mismatch = 0, q32_worst = 0;
  if (xmr_ld_sched_f32_init(&mf, XMR_LD_SCHED_N, XMR_LD_SCHED_K, xmr_ld_sched_s, xmr_ld_sched_phi,
                            xmr_ld_sched_w, XMR_LD_SCHED_PERIOD) != 0 ||
      xmr_ld_sched_q32_init(&mq, XMR_LD_SCHED_Q32_N, XMR_LD_SCHED_Q32_K, xmr_ld_sched_q32_s,
                            xmr_ld_sched_q32_phi, xmr_ld_sched_q32_w_q31) != 0) {
    emit("firmware: bad scheduled parameters\n");
    return 0;
  }
  xmr_ld_sched_f32_reset(&mf, xmr_fws_y[0], xmr_fws_s[0]);
  xmr_ld_sched_q32_reset(&mq, xmr_fws_y_q32[0], xmr_fws_s_q32[0]);
  for (k = 0; k < XMR_FWS_SAMPLES; ++k) {
    const float out = xmr_fw_sched_step(&mf, xmr_fws_y[k], xmr_fws_s[k]);
    const uint32_t oq = xmr_ld_sched_q32_compensate(&mq, xmr_fws_y_q32[k], xmr_fws_s_q32[k]);
    const int32_t dq = (int32_t)(oq - xmr_fws_expected_q32[k]);
    const uint32_t adq = (uint32_t)(dq < 0 ? -dq : dq);
    if (out != xmr_fws_expected_f32[k]) ++float_mismatch;
    if (adq > q32_worst) q32_worst = adq;
  }
  return report("firmware, scheduled model: ", XMR_FWS_SAMPLES, float_mismatch, q32_worst);
}

int main(void) {
  static xmr_ld_f32 mf, pf;
  static xmr_ld_q32 mq, pq;
  int ok;
  if (xmr_ld_f32_init(&mf, XMR_LD_PARAMS_N, xmr_ld_params_phi, xmr_ld_params_w,
                      XMR_LD_PARAMS_PERIOD) != 0 ||
      xmr_ld_q32_init(&mq, XMR_LD_PARAMS_Q32_N, xmr_ld_params_q32_phi, xmr_ld_params_q32_w_q31) !=
          0 ||
      xmr_ld_f32_init(&pf, XMR_LD_POS_N, xmr_ld_pos_phi, xmr_ld_pos_w, XMR_LD_POS_PERIOD) != 0 ||
      xmr_ld_f32_set_modulation(&pf, xmr_ld_pos_mod, XMR_LD_POS_MOD_CELLS) != 0 ||
      xmr_ld_q32_init(&pq, XMR_LD_POS_Q32_N, xmr_ld_pos_q32_phi, xmr_ld_pos_q32_w_q31) != 0 ||
      xmr_ld_q32_set_modulation(&pq, xmr_ld_pos_q32_mod_q27, XMR_LD_POS_Q32_MOD_CELLS) != 0) {
    emit("firmware: bad parameters\n");
    finish(0);
  }
  ok = check("firmware: ", &mf, &mq, XMR_FW_SAMPLES, xmr_fw_y, xmr_fw_expected_f32, xmr_fw_y_q32,
             xmr_fw_expected_q32);
  ok = check("firmware, position model: ", &pf, &pq, XMR_FWP_SAMPLES, xmr_fwp_y,
             xmr_fwp_expected_f32, xmr_fwp_y_q32, xmr_fwp_expected_q32) &&
       ok;
  ok = check_sched() && ok;
  /* float: the host's float results bit for bit; q32 within 1e-4 of the period. */
  if (ok) emit("firmware: both models reproduce the host library\n");
  finish(ok);
  return 0;
}
