/* Time the C core alone: gait_sample() over a speed sweep through every gait, no FMI layer.
 * Usage: bench_core [STEPS]. Prints "us_per_step <value> checksum <value>" (the checksum keeps
 * the compiler from dropping the work and lets the caller compare runs). */
#define _POSIX_C_SOURCE 199309L /* clock_gettime under -std=c99 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

/* the model's functions are static (gait_core.h): this harness is their translation unit */
#define GAIT_AMALGAMATION
#include "gait_params.c"
#include "gait_math.c"
#include "gait_core.c"

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv) {
    long steps = argc > 1 ? strtol(argv[1], NULL, 10) : 2000000L;
    double p[GAIT_N_PARAMS], checksum = 0.0, t0, t1;
    GaitCompiled c;
    GaitState s, next;
    GaitSample out;
    long k;
    int i;
    char msg[512];
    (void)gait_ceil; /* part of gait_math.c for the model's sample clock, not used by the core */
    for (i = 0; i < GAIT_N_PARAMS; i++) p[i] = GAIT_PARAM_INFO[i].start;
    if (gait_validate(p, msg, sizeof msg)) { /* gait_compile assumes a valid set */
        fprintf(stderr, "%s\n", msg);
        return 1;
    }
    gait_compile(p, &c);
    gait_state_init(&s);
    t0 = now();
    for (k = 0; k < steps; k++) {
        double u = 4.5 * (double)(k % 20000) / 20000.0; /* 0 .. 4.5 m/s every 20 s: all five gaits */
        gait_sample(&c, &s, u, &out, &next);
        s = next;
        checksum += out.q[k % 12] + (double)out.stance[k % 4];
    }
    t1 = now();
    printf("us_per_step %.6f checksum %.17g\n", 1e6 * (t1 - t0) / (double)steps, checksum);
    return 0;
}
