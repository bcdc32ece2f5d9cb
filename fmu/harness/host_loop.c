/* A fixed-step co-simulation master in C, for runs too long to drive from Python (one simulated
 * hour at h = 1 ms is 3.6 M steps). Usage:
 *
 *   host_loop GUID H STEPS [DUMP_FILE DUMP_EVERY]
 *
 * Two FMI 2 instances get the same input at every communication point j, u_j = profile(j h):
 *   A accumulates its time as many masters do:  t += h   (round-off drifts by ~2.7e-4 T in an hour)
 *   B computes it from the step counter:         t = j h
 * At each point the master sets speed, reads every output, then calls fmi2DoStep(t, h). The FMU's
 * sample clock (gait_model.c) must make both see the same samples: the program prints
 *   steps N max_abs_diff D stance_mismatches M first_mismatch J drift_T X
 * (D over all 40 Real outputs, J = -1 if none, X = max |t_A - t_B| / T) and exits 0, or exits 1 on a
 * failed FMI call. With DUMP_FILE it also writes, for every DUMP_EVERY-th point j, the row
 * [j, u_j, A's 39 Real outputs, A's 4 stance flags] as 45 little-endian doubles, for the test to
 * compare with the Python core. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define N_REAL 39 /* q, qdot, likelihoods, offsets, phases, t_cycle, duty: value references 1..39 */
#define N_BOOL 4  /* stance, value references 40..43 */
#define SAMPLE_PERIOD 1e-3 /* the default sample_period, T */

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    if (status >= fmi2Warning && strcmp(category, "logStatusWarning") != 0)
        fprintf(stderr, "[%s] %s: %s\n", name, category, message);
}

static void *alloc(size_t n, size_t size) { return calloc(n, size); }

/* 0 -> 4.5 m/s and back every 40 s: every gait and both transition directions, many times an hour */
static double profile(double t) { return 2.25 - 2.25 * cos(2.0 * 3.14159265358979323846 * t / 40.0); }

static fmi2Component start(const char *guid, const fmi2CallbackFunctions *cb, const char *name) {
    fmi2Component c = fmi2Instantiate(name, fmi2CoSimulation, guid, "", cb, fmi2False, fmi2False);
    if (!c || fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK ||
        fmi2EnterInitializationMode(c) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK) {
        fprintf(stderr, "host_loop: could not initialise instance %s\n", name);
        exit(1);
    }
    return c;
}

int main(int argc, char **argv) {
    fmi2CallbackFunctions cb = {logger, alloc, free, NULL, NULL};
    fmi2ValueReference vr_real[N_REAL], vr_bool[N_BOOL], vr_speed = 0;
    fmi2Real ra[N_REAL], rb[N_REAL], ua, ub, ta = 0.0, tb, h, max_diff = 0.0, drift = 0.0;
    fmi2Boolean ba[N_BOOL], bb[N_BOOL];
    fmi2Component a, b;
    long steps, j, dump_every = 0, mismatches = 0, first = -1;
    FILE *dump = NULL;
    int i;
    if (argc != 4 && argc != 6) {
        fprintf(stderr, "usage: host_loop GUID H STEPS [DUMP_FILE DUMP_EVERY]\n");
        return 2;
    }
    h = strtod(argv[2], NULL);
    steps = strtol(argv[3], NULL, 10);
    if (argc == 6) {
        dump = fopen(argv[4], "wb");
        dump_every = strtol(argv[5], NULL, 10);
        if (!dump || dump_every < 1) {
            fprintf(stderr, "host_loop: cannot write %s\n", argv[4]);
            return 2;
        }
    }
    for (i = 0; i < N_REAL; i++) vr_real[i] = (fmi2ValueReference)(1 + i);
    for (i = 0; i < N_BOOL; i++) vr_bool[i] = (fmi2ValueReference)(40 + i);
    a = start(argv[1], &cb, "accumulated");
    b = start(argv[1], &cb, "counted");
    for (j = 0; j <= steps; j++) {
        tb = (double)j * h;
        if (fabs(ta - tb) / SAMPLE_PERIOD > drift) drift = fabs(ta - tb) / SAMPLE_PERIOD;
        ua = ub = profile(tb); /* the same input in both, whatever their clocks say */
        if (fmi2SetReal(a, &vr_speed, 1, &ua) > fmi2Warning || fmi2SetReal(b, &vr_speed, 1, &ub) > fmi2Warning ||
            fmi2GetReal(a, vr_real, N_REAL, ra) != fmi2OK || fmi2GetReal(b, vr_real, N_REAL, rb) != fmi2OK ||
            fmi2GetBoolean(a, vr_bool, N_BOOL, ba) != fmi2OK || fmi2GetBoolean(b, vr_bool, N_BOOL, bb) != fmi2OK) {
            fprintf(stderr, "host_loop: access failed at point %ld\n", j);
            return 1;
        }
        for (i = 0; i < N_REAL; i++) {
            /* t_cycle is +inf at standstill in both: equal infinities differ by 0 */
            double d = ra[i] == rb[i] ? 0.0 : fabs(ra[i] - rb[i]);
            if (!(d <= max_diff)) max_diff = d; /* a NaN difference propagates */
        }
        if (memcmp(ba, bb, sizeof ba) != 0 || max_diff > 1e-9) {
            mismatches += memcmp(ba, bb, sizeof ba) != 0;
            if (first < 0) first = j;
        }
        if (dump && j % dump_every == 0) {
            double row[2 + N_REAL + N_BOOL];
            row[0] = (double)j;
            row[1] = ua;
            memcpy(row + 2, ra, sizeof ra);
            for (i = 0; i < N_BOOL; i++) row[2 + N_REAL + i] = ba[i] ? 1.0 : 0.0;
            fwrite(row, sizeof row, 1, dump);
        }
        if (j == steps) break;
        if (fmi2DoStep(a, ta, h, fmi2True) != fmi2OK || fmi2DoStep(b, tb, (double)(j + 1) * h - tb, fmi2True) != fmi2OK) {
            fprintf(stderr, "host_loop: fmi2DoStep failed at point %ld\n", j);
            return 1;
        }
        ta += h;
    }
    if (dump) fclose(dump);
    printf("steps %ld max_abs_diff %.17g stance_mismatches %ld first_mismatch %ld drift_T %.6g\n", steps, max_diff,
           mismatches, first, drift);
    fmi2FreeInstance(a);
    fmi2FreeInstance(b);
    return 0;
}
