/* The paper's equations in C99; see gait_core.h. Operation order follows drake_gait/core
 * literally (left to right as Python evaluates), which is what makes the phase bit-exact.
 *
 * Part of the translation unit of fmi2_functions.c / fmi3_functions.c, which #include it (every
 * internal symbol static); a tool that compiles each .c file of sources/ on its own gets an empty
 * object from this file instead of a second copy. */
#ifdef GAIT_AMALGAMATION
#include "gait_core.h"

#include <math.h> /* macros only: the functions are gait_math.c's */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GAIT_PI 3.141592653589793238462643383279502884
#define GAIT_TWO_PI (2.0 * GAIT_PI) /* equations.TWO_PI = 2.0 * np.pi */

/* The flat parameter layout the code below indexes into; a change in parameter_specs() that
 * breaks it stops the build here instead of silently reading the wrong slot. */
#define GAIT_STATIC_ASSERT(cond, tag) typedef char gait_static_assert_##tag[(cond) ? 1 : -1]
GAIT_STATIC_ASSERT(GP_basis_hock_phase2 == GP_basis_shoulder_offset + 35, basis_block);
GAIT_STATIC_ASSERT(GP_footfall_offset_rotary_gallop_rh == GP_footfall_offset_walk_lf + 19, offset_block);
GAIT_STATIC_ASSERT(GP_characteristic_speed_rotary_gallop == GP_characteristic_speed_walk + 4, speed_block);

/* equations.wrap01: x mod 1 in [0, 1) with numpy's divmod sign rule. */
static double wrap01(double x) {
    double r = gait_frac(x);
    if (r != 0.0) {
        if (r < 0.0) r += 1.0;
    } else {
        r = 0.0;
    }
    return r >= 1.0 ? 0.0 : r;
}

static void gait_format_float(double x, char *buf, size_t len) {
    char tmp[40], digits[24];
    int prec, exp10, nd, pos = 0, i;
    char *e;
    if (len == 0) return;
    if (isnan(x)) { snprintf(buf, len, "nan"); return; }
    if (isinf(x)) { snprintf(buf, len, x > 0 ? "inf" : "-inf"); return; }
    if (x == 0.0) { snprintf(buf, len, signbit(x) ? "-0.0" : "0.0"); return; }
    /* shortest digit string that round-trips, as Python's repr picks */
    for (prec = 1; prec <= 17; prec++) {
        snprintf(tmp, sizeof tmp, "%.*e", prec - 1, x);
        if (strtod(tmp, NULL) == x) break;
    }
    e = strchr(tmp, 'e');
    exp10 = atoi(e + 1);
    nd = 0;
    for (i = 0; tmp + i < e; i++)
        if (tmp[i] >= '0' && tmp[i] <= '9') digits[nd++] = tmp[i];
    digits[nd] = '\0';
    char out[64];
    if (x < 0) out[pos++] = '-';
    if (exp10 >= -4 && exp10 < 16) { /* fixed notation, as repr uses in this range */
        if (exp10 >= 0) {
            for (i = 0; i <= exp10; i++) out[pos++] = i < nd ? digits[i] : '0';
            out[pos++] = '.';
            if (nd > exp10 + 1) {
                for (i = exp10 + 1; i < nd; i++) out[pos++] = digits[i];
            } else {
                out[pos++] = '0';
            }
        } else {
            out[pos++] = '0';
            out[pos++] = '.';
            for (i = 0; i < -exp10 - 1; i++) out[pos++] = '0';
            for (i = 0; i < nd; i++) out[pos++] = digits[i];
        }
        out[pos] = '\0';
    } else {
        out[pos++] = digits[0];
        if (nd > 1) {
            out[pos++] = '.';
            for (i = 1; i < nd; i++) out[pos++] = digits[i];
        }
        snprintf(out + pos, sizeof out - (size_t)pos, "e%c%02d", exp10 < 0 ? '-' : '+', abs(exp10));
    }
    snprintf(buf, len, "%s", out);
}

static const char *const GAIT_NAMES[GAIT_N_GAITS] = {"walk", "trot", "canter", "transverse_gallop",
                                                     "rotary_gallop"};
static const char *const LEG_NAMES[GAIT_N_LEGS] = {"lf", "lh", "rf", "rh"};

static int fail(char *msg, size_t len, const char *name, double value, const char *rule) {
    char v[40];
    gait_format_float(value, v, sizeof v);
    if (msg && len) snprintf(msg, len, "parameter '%s' = %s is invalid: %s", name, v, rule);
    return 1;
}

/* params.validate, same rules in the same order (so the same first failure and message). */
static int gait_validate(const double p[GAIT_N_PARAMS], char *msg, size_t len) {
    char rule[256], num[40], name[64];
    int i, g, l;
    for (i = 0; i < GAIT_N_PARAMS; i++) {
        if (GAIT_PARAM_INFO[i].is_boolean) {
            if (p[i] != 0.0 && p[i] != 1.0) return fail(msg, len, GAIT_PARAM_INFO[i].name, p[i], "must be true or false");
        } else if (!isfinite(p[i])) {
            return fail(msg, len, GAIT_PARAM_INFO[i].name, p[i], "must be finite (not NaN or infinite)");
        }
    }
    for (g = 0; g < GAIT_N_GAITS; g++) {
        for (l = 0; l < GAIT_N_LEGS; l++) {
            double o = p[GP_footfall_offset_walk_lf + 4 * g + l];
            if (!(0.0 <= o && o < 1.0)) {
                snprintf(name, sizeof name, "footfall_offset_%s_%s", GAIT_NAMES[g], LEG_NAMES[l]);
                return fail(msg, len, name, o, "must lie in [0, 1) (a fraction of one cycle)");
            }
        }
    }
    {
        const double *v = p + GP_characteristic_speed_walk;
        if (!(v[0] > 0.0)) return fail(msg, len, "characteristic_speed_walk", v[0], "must be > 0 body lengths per second");
        for (i = 1; i < GAIT_N_GAITS; i++) {
            if (!(v[i] > v[i - 1])) {
                gait_format_float(v[i - 1], num, sizeof num);
                snprintf(rule, sizeof rule, "must be greater than characteristic_speed_%s = %s (speeds strictly increasing)",
                         GAIT_NAMES[i - 1], num);
                snprintf(name, sizeof name, "characteristic_speed_%s", GAIT_NAMES[i]);
                return fail(msg, len, name, v[i], rule);
            }
        }
    }
    if (!(0.0 <= p[GP_transition_ratio] && p[GP_transition_ratio] < 0.5))
        return fail(msg, len, "transition_ratio", p[GP_transition_ratio],
                    "must satisfy 0 <= r < 0.5 (at r = 0.5 the plateaus of eqs 11-12 touch and eq 13 divides by zero)");
    if (!(p[GP_sensitivity] > 0.0)) return fail(msg, len, "sensitivity", p[GP_sensitivity], "must be > 0 (eq 14)");
    if (!(p[GP_swing_time] > 0.0)) return fail(msg, len, "swing_time", p[GP_swing_time], "must be > 0 s (eq 18)");
    if (!(p[GP_stance_stride] > 0.0)) return fail(msg, len, "stance_stride", p[GP_stance_stride], "must be > 0 m (eq 19)");
    if (!(p[GP_body_length] > 0.0)) return fail(msg, len, "body_length", p[GP_body_length], "must be > 0 m");
    if (!(0.0 < p[GP_sample_period] && p[GP_sample_period] <= 0.1))
        return fail(msg, len, "sample_period", p[GP_sample_period], "must satisfy 0 < T <= 0.1 s");
    if (!(p[GP_max_speed] > 0.0)) return fail(msg, len, "max_speed", p[GP_max_speed], "must be > 0 m/s");
    if (!(p[GP_speed_filter_time_constant] >= 0.0))
        return fail(msg, len, "speed_filter_time_constant", p[GP_speed_filter_time_constant],
                    "must be >= 0 s (0 switches the smoother off)");
    {
        const int idx[2] = {GP_q_front, GP_q_hind};
        const char *names[2] = {"q_front", "q_hind"};
        for (i = 0; i < 2; i++) {
            double q = p[idx[i]];
            if (!(q * p[GP_max_speed] + 1.0 > 0.0)) {
                gait_format_float(p[GP_max_speed], num, sizeof num);
                snprintf(rule, sizeof rule,
                         "must keep the scaling factor q*v + 1 positive up to max_speed = %s m/s (q > %.6g)", num,
                         -1.0 / p[GP_max_speed]);
                return fail(msg, len, names[i], q, rule);
            }
        }
    }
    if (p[GP_circular_blend] != 0.0) {
        /* the circular mean of two offsets half a cycle apart is undefined (eq 15, circular option) */
        for (g = 0; g + 1 < GAIT_N_GAITS; g++) {
            for (l = 0; l < GAIT_N_LEGS; l++) {
                double a = p[GP_footfall_offset_walk_lf + 4 * g + l];
                double b = p[GP_footfall_offset_walk_lf + 4 * (g + 1) + l];
                double gap = gait_frac(b - a);
                if (gap < 0.0) gap += 1.0;
                if (fabs(gap - 0.5) < 0.05) {
                    gait_format_float(a, num, sizeof num);
                    snprintf(rule, sizeof rule,
                             "must not lie within 0.05 of half a cycle from footfall_offset_%s_%s = %s when "
                             "circular_blend is on (the circular mean of opposite offsets is undefined)",
                             GAIT_NAMES[g], LEG_NAMES[l], num);
                    snprintf(name, sizeof name, "footfall_offset_%s_%s", GAIT_NAMES[g + 1], LEG_NAMES[l]);
                    return fail(msg, len, name, b, rule);
                }
            }
        }
    }
    return 0;
}

/* eqs (11)-(13): equations.transition_bounds and equations._membership_lines */
static void membership_lines(GaitCompiled *c, const double v_bl[GAIT_N_GAITS], double r) {
    int i;
    for (i = 0; i < GAIT_N_GAITS; i++) {
        c->v_start_bl[i] = v_bl[i];
        c->v_end_bl[i] = v_bl[i];
    }
    for (i = 1; i < GAIT_N_GAITS; i++) c->v_start_bl[i] = v_bl[i] - r * (v_bl[i] - v_bl[i - 1]); /* eq (11) */
    for (i = 0; i < GAIT_N_GAITS - 1; i++) c->v_end_bl[i] = v_bl[i] + r * (v_bl[i + 1] - v_bl[i]); /* eq (12) */
    /* eq (13), corrected: the rising branch runs 0 -> 1; a line that never binds gets slope 0, intercept 2 */
    for (i = 0; i < GAIT_N_GAITS; i++) {
        c->rise_slope[i] = 0.0;
        c->rise_icpt[i] = 2.0;
        c->fall_slope[i] = 0.0;
        c->fall_icpt[i] = 2.0;
    }
    for (i = 1; i < GAIT_N_GAITS; i++) {
        c->rise_slope[i] = 1.0 / (c->v_start_bl[i] - c->v_end_bl[i - 1]);
        c->rise_icpt[i] = -c->v_end_bl[i - 1] * c->rise_slope[i];
    }
    for (i = 0; i < GAIT_N_GAITS - 1; i++) {
        c->fall_slope[i] = -1.0 / (c->v_start_bl[i + 1] - c->v_end_bl[i]);
        c->fall_icpt[i] = c->v_start_bl[i + 1] / (c->v_start_bl[i + 1] - c->v_end_bl[i]);
    }
}

static void gait_compile(const double p[GAIT_N_PARAMS], GaitCompiled *c) {
    int j, g, l;
    memset(c, 0, sizeof *c);
    for (j = 0; j < GAIT_N_JOINTS; j++) {
        int leg = j / 3;
        int front = (leg == 0 || leg == 2); /* LEGS = lf, lh, rf, rh */
        int basis_joint = (front ? 0 : 3) + j % 3; /* BASIS_JOINTS = front joints then hind joints */
        const double *b = p + GP_basis_shoulder_offset + 6 * basis_joint;
        c->offset[j] = b[0];
        c->scaled_offset[j] = b[1];
        c->a1[j] = b[2];
        c->phase1[j] = b[3];
        c->a2[j] = b[4];
        c->phase2[j] = b[5];
        c->is_front[j] = front;
    }
    for (g = 0; g < GAIT_N_GAITS; g++) {
        for (l = 0; l < GAIT_N_LEGS; l++) {
            double o = p[GP_footfall_offset_walk_lf + 4 * g + l];
            c->offsets[g][l] = o;
            c->cos_offsets[g][l] = gait_cos(GAIT_TWO_PI * o);
            c->sin_offsets[g][l] = gait_sin(GAIT_TWO_PI * o);
        }
    }
    membership_lines(c, p + GP_characteristic_speed_walk, p[GP_transition_ratio]);
    c->q_front = p[GP_q_front];
    c->q_hind = p[GP_q_hind];
    c->sensitivity = p[GP_sensitivity];
    c->swing_time = p[GP_swing_time];
    c->stance_stride = p[GP_stance_stride];
    c->body_length = p[GP_body_length];
    c->sample_period = p[GP_sample_period];
    c->max_speed = p[GP_max_speed];
    c->tau = p[GP_speed_filter_time_constant];
    c->circular_blend = p[GP_circular_blend] != 0.0;
    c->smooth_kernel = p[GP_smooth_kernel] != 0.0;
    if (c->tau > 0.0) { /* generator.smoother_matrix: exact ZOH of the critically damped smoother */
        double h = c->sample_period, tau = c->tau;
        double e = gait_exp(-h / tau);
        c->mat[0] = e * (1.0 + h / tau);
        c->mat[1] = e * h;
        c->mat[2] = -e * h / (tau * tau);
        c->mat[3] = e * (1.0 - h / tau);
    }
}

static void gait_state_init(GaitState *s) {
    s->phase = 0.0;
    s->last_speed = NAN;
    s->filter_speed = NAN;
    s->filter_accel = 0.0;
}

/* eq (22): equations.phase_kernel for one leg */
static void phase_kernel(double x, double duty, double swing, int smooth, double *phi, double *dphi_dx,
                         double *dphi_dduty, int *stance) {
    int st = x < duty;
    double seg_len = st ? duty : (swing > 0.0 ? swing : 1.0);
    double u = (st ? x : x - duty) / seg_len;
    double base = st ? 0.0 : GAIT_PI;
    double h, h_u, h_a, da_dduty, du_dduty, ph;
    if (smooth) { /* C1 cubic Hermite with end slopes 2 pi */
        double a = 2.0 * seg_len;
        double u2 = u * u;
        h = 3.0 * u2 - 2.0 * u2 * u + a * (2.0 * u2 * u - 3.0 * u2 + u);
        h_u = 6.0 * u * (1.0 - u) * (1.0 - a) + a;
        h_a = u * (2.0 * u - 1.0) * (u - 1.0);
        da_dduty = st ? 2.0 : -2.0;
    } else {
        h = u;
        h_u = 1.0;
        h_a = 0.0;
        da_dduty = 0.0;
    }
    du_dduty = (st ? -u : u - 1.0) / seg_len;
    ph = base + GAIT_PI * h;
    if (ph >= GAIT_TWO_PI) ph = ph - GAIT_TWO_PI;
    *phi = ph;
    *dphi_dx = GAIT_PI * h_u / seg_len;
    *dphi_dduty = GAIT_PI * (h_u * du_dduty + h_a * da_dduty);
    *stance = st;
}

static void gait_evaluate(const GaitCompiled *c, double master, double v, double vdot, GaitSample *o) {
    double v_bl = v / c->body_length;
    double vdot_bl = vdot / c->body_length;
    double m[GAIT_N_GAITS], dm[GAIT_N_GAITS], d_big_m[GAIT_N_GAITS];
    double total = 0.0, dtotal = 0.0;
    double dr_df[GAIT_N_LEGS], dphi_dt[GAIT_N_LEGS];
    double denom, swing, d_duty, s_f, s_h;
    int i, l, j;

    for (i = 0; i < GAIT_N_GAITS; i++) {
        /* eq (13): trapezoidal membership and its slope */
        double rise = c->rise_slope[i] * v_bl + c->rise_icpt[i];
        double fall = c->fall_slope[i] * v_bl + c->fall_icpt[i];
        double lin = fall < rise ? fall : rise;
        double mu = lin < 0.0 ? 0.0 : (lin > 1.0 ? 1.0 : lin);
        double dmu = (lin > 0.0 && lin < 1.0) ? (rise < fall ? c->rise_slope[i] : c->fall_slope[i]) : 0.0;
        /* eq (14): tanh smoothing */
        double th = gait_tanh(c->sensitivity * (mu - 0.5));
        m[i] = 0.5 * (th + 1.0);
        dm[i] = 0.5 * c->sensitivity * (1.0 - th * th) * dmu;
    }
    for (i = 0; i < GAIT_N_GAITS; i++) total += m[i];
    for (i = 0; i < GAIT_N_GAITS; i++) dtotal += dm[i];
    for (i = 0; i < GAIT_N_GAITS; i++) { /* eq (14): normalisation */
        o->likelihoods[i] = m[i] / total;
        d_big_m[i] = (dm[i] - o->likelihoods[i] * dtotal) / total;
    }
    for (l = 0; l < GAIT_N_LEGS; l++) { /* eq (15), or its circular-mean variant */
        if (!c->circular_blend) {
            double r = 0.0, dr = 0.0;
            for (i = 0; i < GAIT_N_GAITS; i++) r += o->likelihoods[i] * c->offsets[i][l];
            for (i = 0; i < GAIT_N_GAITS; i++) dr += d_big_m[i] * c->offsets[i][l];
            o->offsets[l] = r;
            dr_df[l] = dr;
        } else {
            double x = 0.0, y = 0.0, dx = 0.0, dy = 0.0;
            for (i = 0; i < GAIT_N_GAITS; i++) x += o->likelihoods[i] * c->cos_offsets[i][l];
            for (i = 0; i < GAIT_N_GAITS; i++) y += o->likelihoods[i] * c->sin_offsets[i][l];
            for (i = 0; i < GAIT_N_GAITS; i++) dx += d_big_m[i] * c->cos_offsets[i][l];
            for (i = 0; i < GAIT_N_GAITS; i++) dy += d_big_m[i] * c->sin_offsets[i][l];
            o->offsets[l] = wrap01(gait_atan2(y, x) / GAIT_TWO_PI);
            dr_df[l] = (x * dy - y * dx) / (x * x + y * y) / GAIT_TWO_PI;
        }
    }
    /* eqs (18)-(21): timing in the form that is finite at v = 0 */
    denom = c->stance_stride + c->swing_time * v;
    o->rate = v / denom;
    o->duty = c->stance_stride / denom;
    swing = c->swing_time * v / denom;
    d_duty = -c->stance_stride * c->swing_time / (denom * denom);
    o->t_cycle = v > 0.0 ? denom / v : INFINITY;
    for (l = 0; l < GAIT_N_LEGS; l++) {
        double x = wrap01(master - o->offsets[l]); /* eqs (17), (24): leg phase lags by R_df */
        double phi, dphi_dx, dphi_dduty, dx_dt;
        phase_kernel(x, o->duty, swing, c->smooth_kernel, &phi, &dphi_dx, &dphi_dduty, &o->stance[l]);
        dx_dt = o->rate - dr_df[l] * vdot_bl;
        dphi_dt[l] = dphi_dx * dx_dt + dphi_dduty * (d_duty * vdot);
        o->phases[l] = phi;
    }
    s_f = c->q_front * v + 1.0; /* eq (8) */
    s_h = c->q_hind * v + 1.0;  /* eq (9) */
    for (j = 0; j < GAIT_N_JOINTS; j++) { /* eqs (2)-(7) */
        int leg = j / 3;
        double s = c->is_front[j] ? s_f : s_h;
        double ds = (c->is_front[j] ? c->q_front : c->q_hind) * vdot;
        double phi = o->phases[leg];
        double arg1 = phi + c->phase1[j];
        double arg2 = 2.0 * phi + c->phase2[j];
        double s1, c1, s2, c2, shape, dq_dphi;
        gait_sincos(arg1, &s1, &c1);
        gait_sincos(arg2, &s2, &c2);
        shape = c->scaled_offset[j] + c->a1[j] * c1 + c->a2[j] * c2;
        dq_dphi = -s * (c->a1[j] * s1 + 2.0 * c->a2[j] * s2);
        o->q[j] = c->offset[j] + s * shape;
        o->qdot[j] = dq_dphi * dphi_dt[leg] + shape * ds;
    }
}

/* generator._advance_filter + TrajectoryGenerator._sample (eq 25's phase update). */
static void gait_sample(const GaitCompiled *c, const GaitState *s, double u, GaitSample *out, GaitState *next) {
    double v, vdot, nfv, nfa;
    if (c->tau > 0.0) {
        int fresh = isnan(s->filter_speed); /* the smoother starts at rest at the first command */
        double fv = fresh ? u : s->filter_speed;
        double fa = fresh ? 0.0 : s->filter_accel;
        double dv = fv - u;
        nfv = u + c->mat[0] * dv + c->mat[1] * fa;
        nfa = c->mat[2] * dv + c->mat[3] * fa;
        v = fv > 0.0 ? fv : 0.0;
        vdot = fv > 0.0 ? fa : 0.0;
    } else {
        v = u;
        vdot = isnan(s->last_speed) ? 0.0 : (v - s->last_speed) / c->sample_period;
        nfv = s->filter_speed;
        nfa = s->filter_accel;
    }
    gait_evaluate(c, s->phase, v, vdot, out);
    out->speed = v;
    if (next) {
        double nxt = s->phase + c->sample_period * out->rate;
        if (nxt >= 1.0) nxt -= 1.0;
        next->phase = nxt;
        next->last_speed = v;
        next->filter_speed = nfv;
        next->filter_accel = nfa;
    }
}
#else
typedef int gait_core_c_is_compiled_by_the_fmi_glue; /* ISO C forbids an empty translation unit */
#endif
