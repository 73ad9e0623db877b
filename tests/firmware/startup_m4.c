/* Vector table and reset handler for the Cortex-M4 firmware test: zero .bss, enable the FPU,
 * run main. */
#include <stdint.h>

extern uint32_t __bss_start, __bss_end, __stack_top;
int main(void);

void xmr_reset(void) {
  uint32_t* p;
  for (p = &__bss_start; p < &__bss_end; ++p) *p = 0;
  *(volatile uint32_t*)0xE000ED88u |= (0xFu << 20); /* CPACR: CP10, CP11 full access */
  __asm__ volatile("dsb\n isb");
  main();
  for (;;) {
  }
}

__attribute__((section(".vectors"), used))
const void* const xmr_vectors[2] = {&__stack_top, (const void*)xmr_reset};
