/* gait_math.c against the system's libm. Usage: math_check [SAMPLES]
 *
 * For each function, random arguments over the ranges the model produces and beyond; prints
 *   <name> max_ulp <value> max_abs <value>
 * per function (errors in units of the last place of libm's result, and absolute) and exits 0, or
 * exits 1 if a special case (zeros, infinities, NaN, signs) differs. Built with -lm, unlike the FMU. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define GAIT_AMALGAMATION
#include "gait_math.c"

static uint64_t rng = 88172645463325252ULL;
static double uniform(double a, double b) {
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return a + (b - a) * (double)(rng >> 11) / 9007199254740992.0;
}

static double ulps(double got, double ref) {
    double u;
    if (got == ref) return 0.0;
    if (!isfinite(ref) || !isfinite(got)) return INFINITY;
    u = nextafter(fabs(ref), INFINITY) - fabs(ref);
    if (ref == 0.0) u = 4.9406564584124654e-324;
    return fabs(got - ref) / u;
}

typedef struct {
    const char *name;
    double max_ulp, max_abs;
} Stat;

static void record(Stat *s, double got, double ref) {
    double e = ulps(got, ref), a = fabs(got - ref);
    if (e > s->max_ulp) s->max_ulp = e;
    if (a > s->max_abs) s->max_abs = a;
}

/* special cases: zeros (with sign), infinities and NaN exactly; other results within 4 ulp */
static int same(double a, double b) {
    if (isnan(b) || isinf(b) || b == 0.0) return (isnan(a) && isnan(b)) || (a == b && signbit(a) == signbit(b));
    return ulps(a, b) <= 4.0;
}

int main(int argc, char **argv) {
    long n = argc > 1 ? strtol(argv[1], NULL, 10) : 1000000L, i;
    Stat st[7] = {{"sin", 0, 0}, {"cos", 0, 0}, {"exp", 0, 0}, {"tanh", 0, 0},
                  {"atan2", 0, 0}, {"frac", 0, 0}, {"ceil", 0, 0}};
    int bad = 0, k;
    for (i = 0; i < n; i++) {
        /* phases in [0, 4 pi) plus basis phases, then wide */
        double x = i % 4 ? uniform(-20.0, 20.0) : uniform(-1e6, 1e6), s, c;
        double y, z;
        gait_sincos(x, &s, &c);
        bad |= s != gait_sin(x) || c != gait_cos(x);
        record(&st[0], s, sin(x));
        record(&st[1], c, cos(x));
        y = i % 2 ? uniform(-5.0, 0.0) : uniform(-745.0, 709.0); /* -h/tau, and the whole range */
        record(&st[2], gait_exp(y), exp(y));
        y = i % 2 ? uniform(-3.0, 3.0) : uniform(-30.0, 30.0); /* sensitivity (mu - 1/2) */
        record(&st[3], gait_tanh(y), tanh(y));
        y = uniform(-1.0, 1.0);
        z = uniform(-1.0, 1.0);
        record(&st[4], gait_atan2(y, z), atan2(y, z));
        y = uniform(-3.0, 3.0); /* master phase minus offsets */
        record(&st[5], gait_frac(y), fmod(y, 1.0));
        y = uniform(-1e7, 1e7);
        record(&st[6], gait_ceil(y), ceil(y));
    }
    {
        const double sp[] = {0.0, -0.0, 1.0, -1.0, INFINITY, -INFINITY, NAN, 1e-300, -1e-300, 0.5, 3.0};
        const int m = (int)(sizeof sp / sizeof sp[0]);
        int a, b;
        for (a = 0; a < m; a++) {
            double s, c;
            gait_sincos(sp[a], &s, &c);
            bad |= !same(s, sin(sp[a])) || !same(c, cos(sp[a]));
            bad |= !same(gait_exp(sp[a]), exp(sp[a])) || !same(gait_tanh(sp[a]), tanh(sp[a]));
            bad |= !same(gait_frac(sp[a]), fmod(sp[a], 1.0)) && !(sp[a] == 0.0);
            for (b = 0; b < m; b++)
                if (!same(gait_atan2(sp[a], sp[b]), atan2(sp[a], sp[b]))) {
                    printf("atan2(%g, %g) = %.17g, libm %.17g\n", sp[a], sp[b], gait_atan2(sp[a], sp[b]),
                           atan2(sp[a], sp[b]));
                    bad = 1;
                }
        }
    }
    for (k = 0; k < 7; k++) printf("%s max_ulp %.3g max_abs %.3g\n", st[k].name, st[k].max_ulp, st[k].max_abs);
    if (bad) printf("special cases differ\n");
    return bad;
}
