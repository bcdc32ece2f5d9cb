/* Random, partly illegal FMI 2 call sequences against the FMU sources, meant to be built with
 * -fsanitize=address,undefined (the test suite does). Usage: fuzz_fmi2 SEED ITERATIONS GUID
 *
 * Beyond "no memory error, no crash" it checks the FMU's contract on every call:
 *   - every status is fmi2OK, fmi2Warning or fmi2Error;
 *   - every fmi2Error of a live instance (and every fmi2Warning) comes with a logger message;
 *   - no output read with fmi2OK is NaN (t_cycle may be +inf at standstill, nothing else is infinite).
 * Exits 0 and prints call statistics, or exits 1 naming the first broken rule. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define N_INST 3
#define N_STATES 3
#define VR_T_CYCLE 38

typedef struct {
    fmi2Component c;
    fmi2FMUstate states[N_STATES];
    double time;
} Slot;

static uint64_t rng_state;
static unsigned long n_logged;
static unsigned long n_calls, n_ok, n_warn, n_err;

static uint64_t next_u64(void) { /* xorshift64* */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ULL;
}
static unsigned pick(unsigned n) { return (unsigned)(next_u64() % n); }
static double uniform(double a, double b) { return a + (b - a) * (double)(next_u64() >> 11) / 9007199254740992.0; }

static double any_value(void) {
    switch (pick(10)) {
    case 0: return NAN;
    case 1: return pick(2) ? INFINITY : -INFINITY;
    case 2: return -uniform(0.0, 2.0);
    case 3: return uniform(6.0, 20.0);
    case 4: return 0.0;
    case 5: return uniform(-1e300, 1e300);
    default: return uniform(0.0, 6.0);
    }
}

static fmi2ValueReference any_vr(void) {
    switch (pick(6)) {
    case 0: return (fmi2ValueReference)pick(48);
    case 1: return (fmi2ValueReference)(100 + pick(80));
    case 2: return (fmi2ValueReference)next_u64();
    default: return (fmi2ValueReference)(pick(2) ? pick(44) : 100 + pick(73));
    }
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env, (void)name, (void)category;
    if (!message || !message[0]) {
        fprintf(stderr, "empty log message (status %d)\n", (int)status);
        exit(1);
    }
    n_logged++;
}

static void fail(const char *what, unsigned long iter) {
    fprintf(stderr, "iteration %lu: %s\n", iter, what);
    exit(1);
}

static fmi2Status check(fmi2Status st, int live, unsigned long logged_before, unsigned long iter) {
    n_calls++;
    if (st == fmi2OK) n_ok++;
    else if (st == fmi2Warning) n_warn++;
    else if (st == fmi2Error) n_err++;
    else fail("status other than OK, Warning, Error", iter);
    if (live && st != fmi2OK && n_logged == logged_before) fail("an Error or Warning without a logger message", iter);
    return st;
}

int main(int argc, char **argv) {
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    Slot slots[N_INST];
    unsigned char buf[4096];
    size_t buf_len = 0;
    unsigned long iter, iters;
    const char *guid;
    int i;
    if (argc < 4) {
        fprintf(stderr, "usage: %s SEED ITERATIONS GUID\n", argv[0]);
        return 2;
    }
    rng_state = strtoull(argv[1], NULL, 10) * 0x9E3779B97F4A7C15ULL + 1;
    iters = strtoul(argv[2], NULL, 10);
    guid = argv[3];
    memset(slots, 0, sizeof slots);

    for (iter = 0; iter < iters; iter++) {
        Slot *s = &slots[pick(N_INST)];
        fmi2Component c = s->c;
        unsigned long before = n_logged;
        int live = c != NULL;
        fmi2Status st;
        unsigned action = pick(22);
        if (!c && action > 1 && pick(4)) action = 0; /* mostly work on live instances */
        switch (action) {
        case 0: /* instantiate */
            if (!s->c) {
                s->c = fmi2Instantiate("fuzz", pick(10) ? fmi2CoSimulation : fmi2ModelExchange,
                                       pick(10) ? guid : "{bad}", "", &cb, fmi2False, (fmi2Boolean)pick(2));
                s->time = 0.0;
            }
            break;
        case 1: /* free (its FMU states first: they belong to the instance) */
            if (s->c) {
                for (i = 0; i < N_STATES; i++) fmi2FreeFMUstate(s->c, &s->states[i]);
                fmi2FreeInstance(s->c);
                s->c = NULL;
            }
            break;
        case 2:
            s->time = pick(8) ? 0.0 : uniform(-5.0, 5.0);
            st = check(fmi2SetupExperiment(c, pick(2), 1e-6, pick(20) ? s->time : NAN, pick(3) == 0,
                                           s->time + uniform(-0.1, 2.0)),
                       live, before, iter);
            break;
        case 3: check(fmi2EnterInitializationMode(c), live, before, iter); break;
        case 4: check(fmi2ExitInitializationMode(c), live, before, iter); break;
        case 5: check(pick(4) ? fmi2Terminate(c) : fmi2Reset(c), live, before, iter); break;
        case 6:
        case 7: { /* set speed or parameters */
            fmi2ValueReference vr[4];
            fmi2Real v[4];
            size_t n = 1 + pick(4);
            size_t k;
            for (k = 0; k < n; k++) {
                vr[k] = pick(2) ? 0 : any_vr();
                v[k] = any_value();
            }
            check(fmi2SetReal(c, vr, n, v), live, before, iter);
            break;
        }
        case 8:
        case 9: { /* read outputs and parameters */
            fmi2ValueReference vr[60];
            fmi2Real v[60];
            size_t n = 1 + pick(60), k;
            int all_outputs = pick(2);
            for (k = 0; k < n; k++) vr[k] = all_outputs ? (fmi2ValueReference)(1 + k % 39) : any_vr();
            st = check(fmi2GetReal(c, vr, n, v), live, before, iter);
            if (st == fmi2OK)
                for (k = 0; k < n; k++) {
                    if (isnan(v[k])) fail("NaN output", iter);
                    if (isinf(v[k]) && vr[k] != VR_T_CYCLE) fail("infinite output", iter);
                }
            break;
        }
        case 10: {
            fmi2ValueReference vr[4] = {40, 41, 42, 43};
            fmi2Boolean v[4];
            if (pick(3) == 0) vr[pick(4)] = any_vr();
            check(fmi2GetBoolean(c, vr, 4, v), live, before, iter);
            break;
        }
        case 11: {
            fmi2ValueReference vr[1] = {pick(2) ? any_vr() : (fmi2ValueReference)(100 + 70 + pick(2))};
            fmi2Boolean v[1] = {(fmi2Boolean)pick(3)};
            check(fmi2SetBoolean(c, vr, 1, v), live, before, iter);
            break;
        }
        case 12:
        case 13:
        case 14: { /* doStep from the FMU's own time (mostly) */
            double h = pick(10) ? uniform(0.0, 0.01) : (pick(2) ? uniform(-0.01, 0.2) : any_value());
            double t = s->time;
            fmi2Real last;
            if (pick(10) == 0) t = any_value();
            st = check(fmi2DoStep(c, t, h, fmi2True), live, before, iter);
            if (st == fmi2OK && fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last) == fmi2OK) s->time = last;
            break;
        }
        case 15: /* get an FMU state into a pool slot (new or re-used) */
            if (c) check(fmi2GetFMUstate(c, &s->states[pick(N_STATES)]), live, before, iter);
            break;
        case 16: {
            fmi2FMUstate fs = s->states[pick(N_STATES)];
            if (c && fs) {
                fmi2Real last;
                if (check(fmi2SetFMUstate(c, fs), live, before, iter) == fmi2OK &&
                    fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &last) == fmi2OK)
                    s->time = last;
            }
            break;
        }
        case 17:
            if (c) check(fmi2FreeFMUstate(c, &s->states[pick(N_STATES)]), live, before, iter);
            break;
        case 18: { /* serialize a pool state */
            fmi2FMUstate fs = s->states[pick(N_STATES)];
            size_t size = 0;
            if (c && fs && check(fmi2SerializedFMUstateSize(c, fs, &size), live, before, iter) == fmi2OK) {
                if (size > sizeof buf) fail("serialized size larger than expected", iter);
                if (check(fmi2SerializeFMUstate(c, fs, (fmi2Byte *)buf, pick(8) ? size : size / 2), live,
                          n_logged, iter) == fmi2OK)
                    buf_len = size;
            }
            break;
        }
        case 19: { /* deserialize the buffer, sometimes corrupted or truncated */
            unsigned char tmp[4096];
            size_t len = buf_len;
            int k = (int)pick(4);
            fmi2FMUstate *slot = &s->states[pick(N_STATES)];
            if (!c || len == 0) break;
            memcpy(tmp, buf, len);
            while (k-- > 0 && pick(2)) tmp[pick((unsigned)len)] ^= (unsigned char)(1 + pick(255));
            if (pick(6) == 0) len = pick((unsigned)len);
            check(fmi2DeSerializeFMUstate(c, (const fmi2Byte *)tmp, len, slot), live, before, iter);
            break;
        }
        case 20: { /* NULL arguments */
            fmi2Real v[1];
            switch (pick(4)) {
            case 0: check(fmi2GetReal(c, NULL, 1, v), live, before, iter); break;
            case 1: check(fmi2SetReal(c, NULL, 2, NULL), live, before, iter); break;
            case 2: check(fmi2GetFMUstate(c, NULL), live, before, iter); break;
            default: check(fmi2DeSerializeFMUstate(c, NULL, 10, NULL), live, before, iter); break;
            }
            break;
        }
        default: { /* the rest of the API */
            const fmi2String cats[2] = {"logStatusError", pick(2) ? "logEvents" : "bogus"};
            fmi2Integer iv[1];
            fmi2String sv[1];
            fmi2ValueReference vr[1] = {any_vr()};
            fmi2Real r;
            fmi2Status stat;
            switch (pick(7)) {
            case 0: check(fmi2SetDebugLogging(c, (fmi2Boolean)pick(2), pick(3), cats), live, before, iter); break;
            case 1: check(fmi2GetInteger(c, vr, 1, iv), live, before, iter); break;
            case 2: check(fmi2GetString(c, vr, 1, sv), live, before, iter); break;
            case 3: check(fmi2CancelStep(c), live, before, iter); break;
            case 4: check(fmi2GetStatus(c, fmi2DoStepStatus, &stat), live, before, iter); break;
            case 5: check(fmi2GetRealStatus(c, (fmi2StatusKind)pick(4), &r), live, before, iter); break;
            default: check(fmi2GetRealOutputDerivatives(c, vr, 1, iv, &r), live, before, iter); break;
            }
            break;
        }
        }
    }
    for (i = 0; i < N_INST; i++) {
        int k;
        if (!slots[i].c) continue;
        for (k = 0; k < N_STATES; k++) fmi2FreeFMUstate(slots[i].c, &slots[i].states[k]);
        fmi2FreeInstance(slots[i].c);
    }
    printf("calls %lu: ok %lu, warning %lu, error %lu; logged %lu\n", n_calls, n_ok, n_warn, n_err, n_logged);
    return 0;
}
