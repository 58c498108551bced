/* The processor-in-the-loop firmware in C (docs/pil.md): the smcbench C library
 * (libsmcbench_ffi.a for thumbv7em-none-eabihf) linked into a bare-metal C program for the
 * MPS2-AN386 board (Cortex-M4F) as QEMU models it, with Debian's arm-none-eabi-gcc. It is
 * what a user's firmware does with the library: fill an SmcParams, smc_loop_init_f32 once,
 * smc_loop_update_f32 every period. Here the parameters come from the host over UART0 and
 * each sample's error too (the PIL protocol, the SMC_PIL_* constants of smcbench.h);
 * `smcbench pil --firmware` runs it. No C library: the startup, the UART and the timer are
 * below, a few registers each. */
#include <stddef.h>
#include <stdint.h>

#include "smcbench.h"

_Static_assert(sizeof(SmcParams) == SMC_PIL_PARAMS_BYTES, "SmcParams is the wire's layout");
_Static_assert(sizeof(SmcStepF32) + 4 == SMC_PIL_STEP_BYTES, "SmcStepF32 is the wire's layout");

/* ---- the board: CMSDK APB UART0, SysTick, the FPU's enable, semihosting exit ---- */

#define REG(addr) (*(volatile uint32_t *)(addr))
#define UART_DATA REG(0x40004000u)
#define UART_STATE REG(0x40004004u)
#define UART_CTRL REG(0x40004008u)
#define UART_BAUDDIV REG(0x40004010u)
#define UART_TX_FULL 1u
#define UART_RX_FULL 2u
#define SYST_CSR REG(0xE000E010u)
#define SYST_RVR REG(0xE000E014u)
#define SYST_CVR REG(0xE000E018u)
#define SCB_CPACR REG(0xE000ED88u)

static uint8_t getb(void) {
    while (!(UART_STATE & UART_RX_FULL)) {
    }
    return (uint8_t)UART_DATA;
}

static void get(uint8_t *p, size_t n) {
    while (n--) *p++ = getb();
}

static void put(const uint8_t *p, size_t n) {
    while (n--) {
        while (UART_STATE & UART_TX_FULL) {
        }
        UART_DATA = *p++;
    }
}

static void put_u32(uint32_t v) {
    uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
    put(b, 4);
}

/* SysTick ticks between two reads of its 24-bit down-counter */
static uint32_t ticks(uint32_t start, uint32_t end) { return (start - end) & 0xFFFFFFu; }

/* semihosting SYS_EXIT: QEMU exits 0 for ADP_Stopped_ApplicationExit, 1 otherwise */
static void __attribute__((noreturn)) stop(int ok) {
    register uint32_t r0 __asm__("r0") = 0x18;
    register uint32_t r1 __asm__("r1") = ok ? 0x20026u : 0x20023u;
    __asm__ volatile("bkpt 0xAB" : : "r"(r0), "r"(r1) : "memory");
    for (;;) {
    }
}

/* the timer's ticks for exactly 2n instructions (subs, bne): the hello's calibration */
static uint32_t calibrate(uint32_t n) {
    uint32_t t0 = SYST_CVR;
    __asm__ volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n));
    return ticks(t0, SYST_CVR);
}

/* the byte copies a struct's memcpy would make, without a C library */
static void copy(void *dst, const void *src, size_t n) {
    uint8_t *d = dst;
    const uint8_t *s = src;
    while (n--) *d++ = *s++;
}

static SmcLoopF32 loop; /* caller-owned storage: a static, no allocation */

int main(void) {
    UART_BAUDDIV = 16;
    UART_CTRL = 3; /* transmit and receive */
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 5; /* enabled, the core clock */

    enum { CAL = 100000 };
    const uint8_t hello[] = {SMC_PIL_HELLO, 'S', 'M', 'C', 'P', SMC_PIL_VERSION};
    put(hello, sizeof hello);
    put_u32(2 * CAL);
    put_u32(calibrate(CAL));

    for (;;) {
        uint8_t tag = getb();
        if (tag == SMC_PIL_PARAMS) {
            uint8_t len[2];
            get(len, 2);
            uint32_t n = (uint32_t)len[0] | (uint32_t)len[1] << 8;
            int32_t code = SMC_ERR_PARAM;
            if (n == SMC_PIL_PARAMS_BYTES) {
                static uint8_t bytes[SMC_PIL_PARAMS_BYTES];
                SmcParams p;
                get(bytes, sizeof bytes);
                copy(&p, bytes, sizeof p);
                code = smc_loop_init_f32(&loop, &p);
            } else {
                while (n--) getb();
            }
            uint8_t ready = SMC_PIL_READY;
            put(&ready, 1);
            put_u32((uint32_t)code);
        } else if (tag == SMC_PIL_ERROR) {
            uint8_t b[4];
            float e;
            get(b, 4);
            copy(&e, b, 4);
            uint32_t t0 = SYST_CVR;
            SmcStepF32 s = smc_loop_update_f32(&loop, e);
            uint32_t t = ticks(t0, SYST_CVR);
            uint8_t out[1 + sizeof s];
            out[0] = SMC_PIL_STEP;
            copy(out + 1, &s, sizeof s);
            put(out, sizeof out);
            put_u32(t);
        } else if (tag == SMC_PIL_QUIT) {
            stop(1);
        } else {
            stop(0); /* the host does not speak the protocol */
        }
    }
}

/* ---- startup: the vector table, .data and .bss, the FPU ---- */

extern uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end, __stack_top;

void __attribute__((noreturn)) reset(void) {
    SCB_CPACR |= 0xFu << 20; /* CP10 and CP11: the FPU, before any float instruction */
    __asm__ volatile("dsb\n isb");
    uint32_t *src = &__data_load;
    for (uint32_t *d = &__data_start; d < &__data_end;) *d++ = *src++;
    for (uint32_t *d = &__bss_start; d < &__bss_end;) *d++ = 0;
    main();
    stop(0);
}

static void __attribute__((noreturn)) fault(void) { stop(0); }

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))&__stack_top, reset, fault, fault, fault, fault, fault, 0, 0, 0, 0, fault,
    fault, 0, fault, fault,
};
