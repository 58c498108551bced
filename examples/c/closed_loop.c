/* A closed loop in plain C: the voice-coil plant of scenarios/default.toml integrated here,
 * the controller through include/smcbench.h (the paper's ES-SOSMC at 10 kHz).
 *
 *   closed_loop f64|f32 > log.txt
 *
 * One line per sample: the error e fed to the controller and the controller's outputs, as
 * the hexadecimal bits of the IEEE numbers (so that a replay can compare them exactly):
 *   e u_sm sigma w sigma_m branch valid
 * and a summary on stderr. Build: see examples/c/run.sh. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "smcbench.h"

/* plant (eq. (28)-(29)): m x'' = v - G + d(x, x'),  mu v' = K u - v */
static const double M = 0.538, K = 3.28, G = 5.27, MU = 0.0012, U_GR = 1.61;
/* disturbance d = -F_c tanh(x'/v_s) - b x' - F_cog sin(2 pi x / p_cog) */
static const double F_C = 0.25, V_S = 0.001, B = 1.0, F_COG = 0.2, P_COG = 0.01;
static const double X_REF = 0.015, RATE = 10000.0, DURATION = 1.0;
static const double NOISE = 4.58e-5; /* bound of the uniform measurement noise [m] */
static const int SUBSTEPS = 20;      /* semi-implicit Euler steps per control period */

typedef struct { double x, xd, v; } State;

static void plant_period(State *s, double u, double ts) {
    const double h = ts / SUBSTEPS, pi = 3.14159265358979323846;
    for (int i = 0; i < SUBSTEPS; i++) {
        double d = -F_C * tanh(s->xd / V_S) - B * s->xd - F_COG * sin(2.0 * pi * s->x / P_COG);
        s->v += h * (K * u - s->v) / MU;
        s->xd += h * (s->v - G + d) / M;
        s->x += h * s->xd;
    }
}

/* a deterministic uniform noise in [-1, 1) (64-bit LCG, top 53 bits) */
static double noise(uint64_t *z) {
    *z = *z * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(*z >> 11) / 4503599627370496.0 - 1.0;
}

static uint64_t bits64(double x) { uint64_t b; memcpy(&b, &x, sizeof b); return b; }
static uint32_t bits32(float x) { uint32_t b; memcpy(&b, &x, sizeof b); return b; }

int main(int argc, char **argv) {
    int single = argc > 1 && strcmp(argv[1], "f32") == 0;
    if (argc != 2 || (!single && strcmp(argv[1], "f64") != 0)) {
        fprintf(stderr, "usage: closed_loop f64|f32\n");
        return 2;
    }
    SmcParams p;
    smc_params_default(&p);
    SmcLoop loop;
    SmcLoopF32 loop32;
    int rc = single ? smc_loop_init_f32(&loop32, &p) : smc_loop_init(&loop, &p);
    if (rc != SMC_OK) {
        fprintf(stderr, "smc_loop_init: %s\n", smc_error_message(rc));
        return 1;
    }
    /* a bad parameter is refused by name */
    SmcParams bad = p;
    bad.beta1 = 1.5;
    SmcLoop scratch;
    int code = smc_loop_init(&scratch, &bad);
    if (code == SMC_OK) {
        fprintf(stderr, "beta1 = 1.5 was accepted\n");
        return 1;
    }
    fprintf(stderr, "beta1 = 1.5 refused: %s\n", smc_error_message(code));

    State s = {0.0, 0.0, K * U_GR}; /* at rest, the coil force holding the load */
    uint64_t z = 1;
    const double ts = 1.0 / RATE;
    const long n = (long)(DURATION * RATE);
    double energy = 0.0, ss = 0.0;
    long ss_n = 0, settled_at = -1;
    for (long k = 0; k < n; k++) {
        double e = s.x + NOISE * noise(&z) - X_REF;
        double u_sm;
        if (single) {
            float ef = (float)e;
            SmcStepF32 st = smc_loop_update_f32(&loop32, ef);
            printf("%08x %08x %08x %08x %08x %d %d\n", (unsigned)bits32(ef), (unsigned)bits32(st.u_sm),
                   (unsigned)bits32(st.sigma), (unsigned)bits32(st.w), (unsigned)bits32(st.sigma_m),
                   st.branch, st.valid);
            u_sm = st.u_sm;
        } else {
            SmcStep st = smc_loop_update(&loop, e);
            printf("%016llx %016llx %016llx %016llx %016llx %d %d\n", (unsigned long long)bits64(e),
                   (unsigned long long)bits64(st.u_sm), (unsigned long long)bits64(st.sigma),
                   (unsigned long long)bits64(st.w), (unsigned long long)bits64(st.sigma_m),
                   st.branch, st.valid);
            u_sm = st.u_sm;
        }
        energy += fabs(u_sm) * ts;
        double err = fabs(s.x - X_REF);
        if (err > 0.01 * X_REF) settled_at = -1;
        else if (settled_at < 0) settled_at = k;
        if (k >= n / 2) { ss += err * err; ss_n++; }
        plant_period(&s, u_sm + U_GR, ts);
    }
    fprintf(stderr, "%s: energy %.4f V s, settled (1 %% band) at %.4f s, steady RMS %.2f um, x(1 s) = %.4f mm\n",
            single ? "f32" : "f64", energy, settled_at < 0 ? -1.0 : settled_at * ts,
            1e6 * sqrt(ss / ss_n), 1e3 * s.x);
    return (settled_at >= 0 && settled_at * ts < 0.8) ? 0 : 1;
}
