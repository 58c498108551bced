/* The smallest complete use of the C library (docs/microcontroller.md). */
#include <stdio.h>
#include "smcbench.h"

int main(void) {
    SmcParams p;
    smc_params_default(&p);           /* the paper's ES-SOSMC at 10 kHz */
    p.beta2 = 0.2;                    /* change what you need */
    static SmcLoop loop;              /* caller-owned, fixed size, no allocation */
    int rc = smc_loop_init(&loop, &p);
    if (rc != SMC_OK) { fprintf(stderr, "%s\n", smc_error_message(rc)); return 1; }
    double x = 0.0, v = 0.0, dt = 1e-4;  /* stand-in plant: 0.538 kg at 3.28 N/V */
    for (int k = 0; k < 5000; k++) {     /* 0.5 s of the 10 kHz interrupt */
        SmcStep s = smc_loop_update(&loop, x - 0.015);  /* e = x_meas - x_ref [m] */
        v += dt * 3.28 * s.u_sm / 0.538;
        x += dt * v;
    }
    printf("x = %.3f mm after 0.5 s\n", 1e3 * x);
    return (x > 0.0145 && x < 0.0155) ? 0 : 1;
}
