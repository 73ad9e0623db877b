/* The core's binary-angle helpers (compensator/lagging_domain_core.h) against exact values:
 * quarter turns, the wrap of negative and full-period readings, rounding to the nearest step,
 * q16 from q32, and the way back within half a step. Built as C99 with -Wall -Wextra -Werror
 * -pedantic; exits 1 on the first mismatch. */
#include <stdio.h>

#include "xmrsim/compensator/lagging_domain_core.h"

static int failures = 0;
#define CHECK(cond)                                             \
  do {                                                          \
    if (!(cond)) {                                              \
      printf("%s:%d: failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                               \
    }                                                           \
  } while (0)

int main(void) {
  const double step32 = 360.0 / 4294967296.0;
  double a;
  CHECK(xmr_ld_deg_to_q32(0.0) == 0u);
  CHECK(xmr_ld_deg_to_q32(90.0) == 1073741824u);
  CHECK(xmr_ld_deg_to_q32(180.0) == 2147483648u);
  CHECK(xmr_ld_deg_to_q32(270.0) == 3221225472u);
  CHECK(xmr_ld_deg_to_q32(360.0) == 0u);
  CHECK(xmr_ld_deg_to_q32(-90.0) == 3221225472u);
  CHECK(xmr_ld_deg_to_q32(720.0 + 45.0) == 536870912u);
  CHECK(xmr_ld_deg_to_q32(360.0 - 0.25 * step32) == 0u); /* rounds to the full period: 0 */
  CHECK(xmr_ld_deg_to_q32(0.6 * step32) == 1u);          /* to the nearest step */
  CHECK(xmr_ld_deg_to_q32(0.4 * step32) == 0u);
  CHECK(xmr_ld_deg_to_q16(90.0) == 16384u);
  CHECK(xmr_ld_deg_to_q16(359.999) == 0u); /* within half a q16 step of 360 */
  CHECK(xmr_ld_angle_to_q32(3.14159265358979323846, 2 * 3.14159265358979323846) == 2147483648u);
  CHECK(xmr_ld_angle_to_q16(0.5, 2.0) == 16384u); /* mm: a 2 mm pole pair */
  for (a = 0.0; a < 360.0; a += 7.3) {
    const double back = xmr_ld_q32_to_deg(xmr_ld_deg_to_q32(a));
    const double back16 = xmr_ld_q16_to_deg(xmr_ld_deg_to_q16(a));
    CHECK(back - a <= 0.5 * step32 && a - back <= 0.5 * step32);
    CHECK(back16 - a <= 180.0 / 65536.0 + 1e-12 && a - back16 <= 180.0 / 65536.0 + 1e-12);
  }
  if (failures == 0) printf("binary-angle helpers: all checks passed\n");
  return failures == 0 ? 0 : 1;
}
