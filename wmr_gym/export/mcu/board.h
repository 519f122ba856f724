/* The bare-metal board of the Cortex-M3 harnesses (QEMU's lm3s6965evb): start-up, vectors, semihosting's exit,
   and the markers benchmarks/mcu_cost.py cuts the instruction trace at. Included by one harness each. */
#ifndef WMR_BOARD_H
#define WMR_BOARD_H
#include <stdint.h>
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
static void hang(void) { for (;;) { } }
void reset_handler(void)
{
    uint32_t *src = &_sidata, *dst = &_sdata;
    while (dst < &_edata) *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss; ++dst) *dst = 0;
    main();
    hang();
}
__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&_estack), reset_handler, hang, hang, hang, hang, hang, 0, 0, 0, 0, hang, hang, 0, hang, hang,
};
static int semihost(int op, void *arg)
{
    register int r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
/* the markers the instruction trace is cut at: the instructions between their calls are the call measured */
__attribute__((noinline)) void wmr_mark_begin(void) { __asm__ volatile("nop"); }
__attribute__((noinline)) void wmr_mark_end(void) { __asm__ volatile("nop"); }
volatile float sink;

static void spin(uint32_t n) /* 2 instructions an iteration (subs, bne): 2000 for n = 1000 */
{
    __asm__ volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n));
}
#endif
