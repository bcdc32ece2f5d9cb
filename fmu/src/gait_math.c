/* The elementary functions the model needs, without libm.
 *
 * Why: a binary compiled from sources/ by a generic tool (`fmpy compile`, an importer's CMake
 * template) is linked without -lm, and FMI 2 has no place to ask for it; such a library then
 * fails a bare dlopen(RTLD_NOW) with "undefined symbol: sincos" in a host that has not loaded
 * libm itself. With these the FMU needs libc only (snprintf, strtod, memcpy, calloc).
 *
 * Accuracy: within ~1 ulp of the correctly rounded result on the arguments the model produces
 * (fmu/harness/math_check.c measures it against libm; tests/test_fmu_build.py runs it), so the
 * outputs agree with the Python core (numpy's libm) to round-off, as before. None of them enters
 * the master phase update (eq 25 uses + * / only), which stays bit-exact.
 *
 * Constants: pi/2 split into 27-bit pieces (Cody-Waite), ln 2 split at 32 bits, atan(i/8) as
 * hi + lo, and Taylor coefficients 1/n! and 1/n, all computed with 80-digit decimals and written
 * as exact hexadecimal literals.
 *
 * Part of the translation unit of fmi2_functions.c / fmi3_functions.c (static functions). */
#ifdef GAIT_AMALGAMATION
#include <math.h> /* classification macros, NAN, INFINITY: compiler built-ins, no library calls */

#define GM_TWO_OVER_PI 0x1.45f306dc9c883p-1
#define GM_PIO2_1 0x1.921fb54p+0 /* 27 bits each: k * piece is exact for |k| < 2^26 */
#define GM_PIO2_2 0x1.10b461p-30
#define GM_PIO2_3 0x1.a62633p-58
#define GM_PIO2_4 0x1.45c06ep-86
#define GM_PIO2_HI 0x1.921fb54442d18p+0
#define GM_PIO2_LO 0x1.1a62633145c07p-54
#define GM_PI_HI 0x1.921fb54442d18p+1
#define GM_PI_LO 0x1.1a62633145c07p-53
#define GM_LN2_HI 0x1.62e42feep-1 /* 32 bits: k * LN2_HI is exact for |k| < 2^21 */
#define GM_LN2_LO 0x1.a39ef35793c76p-33
#define GM_INV_LN2 0x1.71547652b82fep+0
#define GM_TWO52 4503599627370496.0

static double gm_abs(double x) { return x < 0.0 ? -x : x; }

/* trunc(x) for finite x: the integer part, exact (a double beyond 2^52 is an integer already). */
static double gm_trunc(double x) {
    if (!(gm_abs(x) < GM_TWO52)) return x;
    return (double)(long long)x;
}

/* ceil(x) for finite x. */
static double gait_ceil(double x) {
    double t = gm_trunc(x);
    return t < x ? t + 1.0 : t;
}

/* fmod(x, 1.0): x - trunc(x) is exact (the fraction bits of x); NaN for non-finite x, as fmod. */
static double gait_frac(double x) {
    double r;
    if (!isfinite(x)) return x - x;
    r = x - gm_trunc(x);
    return r == 0.0 && signbit(x) ? -0.0 : r; /* fmod keeps the sign of x, also for a zero result */
}

/* Taylor series on |r| <= pi/4 (+ a rounding margin); the first omitted term is < 2^-80 r. */
static double sin_kernel(double r) {
    double z = r * r;
    double p = 0x1.71b8ef6dcf572p-66; /* +1/21! */
    p = p * z - 0x1.2f49b46814157p-57; /* 1/19! */
    p = p * z + 0x1.952c77030ad4ap-49; /* 1/17! */
    p = p * z - 0x1.ae7f3e733b81fp-41; /* 1/15! */
    p = p * z + 0x1.6124613a86d09p-33; /* 1/13! */
    p = p * z - 0x1.ae64567f544e4p-26; /* 1/11! */
    p = p * z + 0x1.71de3a556c734p-19; /* 1/9! */
    p = p * z - 0x1.a01a01a01a01ap-13; /* 1/7! */
    p = p * z + 0x1.1111111111111p-7;  /* 1/5! */
    p = p * z - 0x1.5555555555555p-3;  /* 1/3! */
    return r + r * z * p;
}

static double cos_kernel(double r) {
    double z = r * r, hz = 0.5 * z, w = 1.0 - hz;
    double p = -0x1.0ce396db7f853p-70; /* -1/22! */
    p = p * z + 0x1.e542ba4020225p-62; /* 1/20! */
    p = p * z - 0x1.6827863b97d97p-53; /* 1/18! */
    p = p * z + 0x1.ae7f3e733b81fp-45; /* 1/16! */
    p = p * z - 0x1.93974a8c07c9dp-37; /* 1/14! */
    p = p * z + 0x1.1eed8eff8d898p-29; /* 1/12! */
    p = p * z - 0x1.27e4fb7789f5cp-22; /* 1/10! */
    p = p * z + 0x1.a01a01a01a01ap-16; /* 1/8! */
    p = p * z - 0x1.6c16c16c16c17p-10; /* 1/6! */
    p = p * z + 0x1.5555555555555p-5;  /* 1/4! */
    /* 1 - z/2 rounds; ((1 - w) - hz) is what that rounding lost (fdlibm's __kernel_cos device) */
    return w + (((1.0 - w) - hz) + z * z * p);
}

/* sin x and cos x with one argument reduction x = k pi/2 + r. Accurate for |x| < 2^26 pi/2
 * (~1e8 rad; the model's arguments are phases plus basis phase parameters, a few rad); beyond,
 * the reduction loses digits (the outputs stay finite). */
static void gait_sincos(double x, double *s, double *c) {
    double k, r, sr, cr;
    long long q;
    if (!isfinite(x)) {
        *s = *c = x - x; /* NaN, as sin(inf) */
        return;
    }
    if (x == 0.0) { /* sin keeps the sign of zero */
        *s = x;
        *c = 1.0;
        return;
    }
    if (gm_abs(x) <= 0x1.921fb54442d18p-1) { /* |x| <= pi/4: no reduction */
        *s = sin_kernel(x);
        *c = cos_kernel(x);
        return;
    }
    k = gm_trunc(x * GM_TWO_OVER_PI + (x < 0.0 ? -0.5 : 0.5));
    r = x - k * GM_PIO2_1; /* exact: k * PIO2_1 is exact and close to x */
    r -= k * GM_PIO2_2;
    r -= k * GM_PIO2_3;
    r -= k * GM_PIO2_4;
    q = gm_abs(k) < GM_TWO52 ? ((long long)k & 3) : 0;
    sr = sin_kernel(r);
    cr = cos_kernel(r);
    switch (q) {
    case 0: *s = sr; *c = cr; break;
    case 1: *s = cr; *c = -sr; break;
    case 2: *s = -sr; *c = -cr; break;
    default: *s = -cr; *c = sr; break;
    }
}

static double gait_sin(double x) {
    double s, c;
    gait_sincos(x, &s, &c);
    return s;
}

static double gait_cos(double x) {
    double s, c;
    gait_sincos(x, &s, &c);
    return c;
}

/* 2^k for integer k in [-1022, 1023], from its bits. */
static double pow2i(int k) {
    union {
        double d;
        unsigned long long u;
    } v;
    v.u = (unsigned long long)(k + 1023) << 52;
    return v.d;
}

/* exp x = 2^k e^r, x = k ln2 + r, |r| <= ln2/2; e^r by its Taylor series (first omitted term < 2^-60). */
static double gait_exp(double x) {
    double k, hi, lo, r, p;
    int ki;
    if (isnan(x)) return x;
    if (x > 709.782712893384) return INFINITY;
    if (x < -745.1332191019412) return 0.0;
    k = gm_trunc(x * GM_INV_LN2 + (x < 0.0 ? -0.5 : 0.5));
    hi = x - k * GM_LN2_HI; /* exact */
    lo = k * GM_LN2_LO;
    r = hi - lo;
    p = 0x1.6827863b97d97p-53; /* 1/18! */
    p = p * r + 0x1.952c77030ad4ap-49;
    p = p * r + 0x1.ae7f3e733b81fp-45;
    p = p * r + 0x1.ae7f3e733b81fp-41;
    p = p * r + 0x1.93974a8c07c9dp-37;
    p = p * r + 0x1.6124613a86d09p-33;
    p = p * r + 0x1.1eed8eff8d898p-29;
    p = p * r + 0x1.ae64567f544e4p-26;
    p = p * r + 0x1.27e4fb7789f5cp-22;
    p = p * r + 0x1.71de3a556c734p-19;
    p = p * r + 0x1.a01a01a01a01ap-16;
    p = p * r + 0x1.a01a01a01a01ap-13;
    p = p * r + 0x1.6c16c16c16c17p-10;
    p = p * r + 0x1.1111111111111p-7;
    p = p * r + 0x1.5555555555555p-5;
    p = p * r + 0x1.5555555555555p-3;
    p = p * r + 0.5;
    p = 1.0 + (r + r * r * p);
    ki = (int)k;
    if (ki > 1023) return p * 2.0 * pow2i(ki - 1);
    if (ki < -1021) return p * pow2i(ki + 1000) * pow2i(-1000); /* subnormal results */
    return p * pow2i(ki);
}

/* e^y - 1 for |y| <= 1.1 by its Taylor series (first omitted term < 2^-60 |y|): no cancellation. */
static double expm1_small(double y) {
    double p = 0x1.0ce396db7f853p-70; /* 1/22! */
    p = p * y + 0x1.71b8ef6dcf572p-66;
    p = p * y + 0x1.e542ba4020225p-62;
    p = p * y + 0x1.2f49b46814157p-57;
    p = p * y + 0x1.6827863b97d97p-53;
    p = p * y + 0x1.952c77030ad4ap-49;
    p = p * y + 0x1.ae7f3e733b81fp-45;
    p = p * y + 0x1.ae7f3e733b81fp-41;
    p = p * y + 0x1.93974a8c07c9dp-37;
    p = p * y + 0x1.6124613a86d09p-33;
    p = p * y + 0x1.1eed8eff8d898p-29;
    p = p * y + 0x1.ae64567f544e4p-26;
    p = p * y + 0x1.27e4fb7789f5cp-22;
    p = p * y + 0x1.71de3a556c734p-19;
    p = p * y + 0x1.a01a01a01a01ap-16;
    p = p * y + 0x1.a01a01a01a01ap-13;
    p = p * y + 0x1.6c16c16c16c17p-10;
    p = p * y + 0x1.1111111111111p-7;
    p = p * y + 0x1.5555555555555p-5;
    p = p * y + 0x1.5555555555555p-3;
    p = p * y + 0.5;
    return y + y * y * p;
}

/* tanh x = e/(e + 2) with e = e^(2x) - 1 near 0, 1 - 2/(e^(2|x|) + 1) beyond. */
static double gait_tanh(double x) {
    double ax = gm_abs(x), t;
    if (isnan(x)) return x;
    if (ax > 22.0) t = 1.0; /* 1 - 2 e^-44 rounds to 1 */
    else if (ax < 0.55) {
        double e = expm1_small(2.0 * ax);
        t = e / (e + 2.0);
    } else {
        t = 1.0 - 2.0 / (gait_exp(2.0 * ax) + 1.0);
    }
    return signbit(x) ? -t : t;
}

/* atan z for z in [0, 1]: atan z = atan c + atan((z - c)/(1 + z c)), c = i/8 nearest z, so the
 * series runs on |t| <= 1/16 (first omitted term < 2^-70). */
static double atan01(double z) {
    static const double hi[9] = {0.0, 0x1.fd5ba9aac2f6ep-4, 0x1.f5b75f92c80ddp-3, 0x1.6f61941e4def1p-2,
                                 0x1.dac670561bb4fp-2, 0x1.1e00babdefeb4p-1, 0x1.4978fa3269ee1p-1,
                                 0x1.700a7c5784634p-1, 0x1.921fb54442d18p-1};
    static const double lo[9] = {0.0, -0x1.cd37686760c17p-59, 0x1.8ab6e3cf7afbdp-57, -0x1.c63aae6f6e918p-56,
                                 0x1.a2b7f222f65e2p-56, -0x1.928df287a668fp-58, 0x1.2419a87f2a458p-56,
                                 -0x1.8c34d25aadef6p-56, 0x1.1a62633145c07p-55};
    int i = (int)(z * 8.0 + 0.5);
    double c = (double)i * 0.125;
    double t = (z - c) / (1.0 + z * c); /* z - c is exact (Sterbenz) */
    double u = t * t;
    double p = 1.0 / 17.0;
    p = -1.0 / 15.0 + u * p;
    p = 1.0 / 13.0 + u * p;
    p = -1.0 / 11.0 + u * p;
    p = 1.0 / 9.0 + u * p;
    p = -1.0 / 7.0 + u * p;
    p = 1.0 / 5.0 + u * p;
    p = -1.0 / 3.0 + u * p;
    return hi[i] + (lo[i] + (t + t * u * p));
}

/* atan2 with C99's special cases (signed zeros, infinities). */
static double gait_atan2(double y, double x) {
    double ax = gm_abs(x), ay = gm_abs(y), a;
    int neg = signbit(y) != 0;
    if (isnan(x) || isnan(y)) return x + y;
    if (ay == 0.0) a = signbit(x) ? GM_PI_HI : 0.0;
    else if (ax == 0.0) a = GM_PIO2_HI;
    else if (isinf(ax) && isinf(ay)) a = x > 0.0 ? 0.5 * GM_PIO2_HI : 1.5 * GM_PIO2_HI;
    else if (isinf(ax)) a = x > 0.0 ? 0.0 : GM_PI_HI;
    else if (isinf(ay)) a = GM_PIO2_HI;
    else if (ay > ax) { /* pi/2 -+ atan(|x/y|): the small term added to pi/2's low part first */
        double r = atan01(ax / ay);
        a = GM_PIO2_HI + (x < 0.0 ? GM_PIO2_LO + r : GM_PIO2_LO - r);
    } else {
        double r = atan01(ay / ax);
        a = x < 0.0 ? GM_PI_HI + (GM_PI_LO - r) : r;
    }
    return neg ? -a : a;
}
#else
typedef int gait_math_c_is_compiled_by_the_fmi_glue; /* ISO C forbids an empty translation unit */
#endif
