/* The installed freestanding core on its own: a play operator of one domain follows a reversal. */
#include <stdio.h>
#include <xmrsim/compensator/lagging_domain_core.h>

int main(void) {
  const float phi[1] = {2.0f}, w[1] = {0.5f};
  xmr_ld_f32 m;
  float e = 0.0f;
  int k;
  if (xmr_ld_f32_init(&m, 1, phi, w, 360.0f) != 0) return 1;
  xmr_ld_f32_reset(&m, 100.0f);
  for (k = 1; k <= 10; ++k) e = xmr_ld_f32_update(&m, 100.0f + (float)k); /* lag saturates */
  printf("e = %g (expected -1)\n", (double)e);
  return e == -1.0f ? 0 : 1;
}
