/* See gait_model.h. The FMU is a sampled system with period T = sample_period: a communication
 * point that is a sample instant shows sample k computed from the committed state and the
 * current input; between instants it shows the latest committed sample (docs/fmu.md).
 *
 * Part of the translation unit of fmi2_functions.c / fmi3_functions.c, which #include it (every
 * internal symbol static); compiled on its own it yields an empty object. */
#ifdef GAIT_AMALGAMATION
#include "gait_model.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* A point of the sample clock within this many sample periods of k T is sample instant k. The
 * compensated clock stays within a few ulp of the exact sum of the step sizes, so c/T is within a
 * few k 2^-53 of k: below this up to ~1e9 samples (11 days at 1 ms), where a host's t += h has
 * drifted by 2.7e-4 T after an hour; and a host would have to step by less than 1e-6 T to place a
 * communication point this close to an instant on purpose (docs/fmu.md). */
#define GM_INSTANT_TOL 1e-6
/* doStep's currentCommunicationPoint may differ from the FMU's time by this many periods: hosts
 * that accumulate t += h drift by round-off, and the drift must not count as a lost step. */
#define GM_SYNC_TOL 1e-6
/* beyond 2^52 samples the tick counter no longer converts exactly to a double */
#define GM_MAX_SAMPLES 4503599627370496.0

static void gm_log(GaitModel *m, GmStatus status, const char *category, const char *fmt, ...) {
    char buf[768];
    va_list ap;
    if (!m || !m->log) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    m->log(m->glue, status, category, buf);
}

static GmStatus gm_fail(GaitModel *m, const char *fmt, ...) {
    char buf[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (m->log) m->log(m->glue, GM_ERROR, "logStatusError", buf);
    m->d.mode = GM_FAILED;
    return GM_ERROR;
}

static const char *gm_mode_name(uint32_t mode) {
    switch (mode) {
    case GM_INSTANTIATED: return "instantiated";
    case GM_INIT: return "initialization mode";
    case GM_STEP: return "step mode";
    case GM_TERMINATED: return "terminated";
    case GM_FAILED: return "error (after a failed call; reset the instance or restore a saved FMU state)";
    default: return "unknown";
    }
}

static GmStatus gm_check(GaitModel *m, const char *fn, unsigned allowed) {
    if (m->d.mode & allowed) return GM_OK;
    return gm_fail(m, "%s: illegal call sequence: not allowed in state %s", fn, gm_mode_name(m->d.mode));
}

static void gm_reset(GaitModel *m) {
    int i;
    memset(&m->d, 0, sizeof m->d);
    m->d.mode = GM_INSTANTIATED;
    for (i = 0; i < GAIT_N_PARAMS; i++) m->d.params[i] = GAIT_PARAM_INFO[i].start;
    m->d.speed = GAIT_SPEED_START;
    m->d.output_delay = GAIT_OUTPUT_DELAY_LOCKED;
    gait_state_init(&m->d.st);
    m->d.at_instant = 1;
    m->compiled = 0;
    m->cur_valid = 0;
}

static void gm_init(GaitModel *m, GmLogFn log, void *glue, int debug_logging) {
    memset(m, 0, sizeof *m);
    m->log = log;
    m->glue = glue;
    m->debug_logging = debug_logging;
    gm_reset(m);
}

static GmStatus ensure_compiled(GaitModel *m, const char *fn) {
    char msg[512];
    if (m->compiled) return GM_OK;
    if (gait_validate(m->d.params, msg, sizeof msg)) return gm_fail(m, "%s: %s", fn, msg);
    gait_compile(m->d.params, &m->c);
    m->compiled = 1;
    return GM_OK;
}

static GmStatus gm_set_debug_logging(GaitModel *m, const char *fn, int on, size_t n, const char *const cats[]) {
    static const char *const known[] = {"logEvents", "logStatusWarning", "logStatusError"};
    GmStatus st = GM_OK;
    size_t i, k;
    if (n > 0 && !cats) return gm_fail(m, "%s: argument categories is NULL", fn);
    for (i = 0; i < n; i++) {
        int found = 0;
        for (k = 0; k < sizeof known / sizeof known[0] && cats[i]; k++) found |= strcmp(cats[i], known[k]) == 0;
        if (!found) { /* a misspelt category costs the host its log settings, not the simulation */
            gm_log(m, GM_WARNING, "logStatusWarning",
                   "%s: unknown log category '%s' ignored (this FMU's categories: logEvents, logStatusWarning, "
                   "logStatusError)", fn, cats[i] ? cats[i] : "(NULL)");
            st = GM_WARNING;
        }
    }
    m->debug_logging = on ? 1 : 0;
    return st;
}

static GmStatus gm_setup(GaitModel *m, const char *fn, double start, int has_stop, double stop) {
    char a[40], b[40];
    if (gm_check(m, fn, GM_INSTANTIATED)) return GM_ERROR;
    gait_format_float(start, a, sizeof a);
    if (!isfinite(start)) return gm_fail(m, "%s: startTime = %s s is invalid: it must be finite", fn, a);
    if (has_stop && !(isfinite(stop) && stop >= start)) {
        gait_format_float(stop, b, sizeof b);
        return gm_fail(m, "%s: stopTime = %s s is invalid: it must be finite and >= startTime = %s s", fn, b, a);
    }
    m->d.t_start = start;
    m->d.time = start;
    m->d.clock_hi = 0.0;
    m->d.clock_lo = 0.0;
    m->d.has_stop = has_stop ? 1 : 0;
    m->d.t_stop = has_stop ? stop : 0.0;
    return GM_OK;
}

static GmStatus gm_enter_init(GaitModel *m, const char *fn) {
    if (gm_check(m, fn, GM_INSTANTIATED)) return GM_ERROR;
    m->d.mode = GM_INIT;
    return GM_OK;
}

static GmStatus gm_exit_init(GaitModel *m, const char *fn) {
    if (gm_check(m, fn, GM_INIT)) return GM_ERROR;
    m->compiled = 0; /* parameters are validated as a set only now: hosts set them one by one */
    if (ensure_compiled(m, fn)) return GM_ERROR;
    m->d.mode = GM_STEP;
    m->d.n = 0;
    m->d.time = m->d.t_start;
    m->d.clock_hi = 0.0;
    m->d.clock_lo = 0.0;
    m->d.at_instant = 1;
    m->cur_valid = 0;
    return GM_OK;
}

static GmStatus gm_terminate(GaitModel *m, const char *fn) {
    if (gm_check(m, fn, GM_STEP)) return GM_ERROR;
    m->d.mode = GM_TERMINATED;
    return GM_OK;
}

static double clamped_speed(GaitModel *m) {
    double u = m->d.speed, vmax = m->d.params[GP_max_speed];
    return u < 0.0 ? 0.0 : (u > vmax ? vmax : u);
}

static GmStatus gm_outputs(GaitModel *m, const char *fn, const GaitSample **out) {
    if (gm_check(m, fn, GM_INIT | GM_STEP | GM_TERMINATED | GM_FAILED)) return GM_ERROR;
    if (m->d.output_delay) { /* no feedthrough: the latest sample strictly before now */
        if (m->d.n > 0) {
            *out = &m->d.last;
            return GM_OK;
        }
        /* before sample 0 there is none: the standstill pose (speed at its start value) shows, so
         * the outputs at t_start depend on parameters only */
        if (ensure_compiled(m, fn)) return GM_ERROR;
        if (!m->cur_valid) {
            gait_sample(&m->c, &m->d.st, GAIT_SPEED_START, &m->cur, NULL);
            m->cur_valid = 1;
        }
        *out = &m->cur;
        return GM_OK;
    }
    if (!m->d.at_instant) { /* between instants: the latest committed sample */
        *out = &m->d.last;
        return GM_OK;
    }
    if (ensure_compiled(m, fn)) return GM_ERROR;
    if (!m->cur_valid) { /* direct feedthrough: sample n from the committed state and the current input */
        gait_sample(&m->c, &m->d.st, clamped_speed(m), &m->cur, &m->cur_next);
        m->cur_valid = 1;
    }
    *out = &m->cur;
    return GM_OK;
}

static GmStatus bad_vr(GaitModel *m, const char *fn, uint32_t vr, const char *type) {
    return gm_fail(m, "%s: value reference %u is not a %s variable of this FMU", fn, (unsigned)vr, type);
}

static int param_index(uint32_t vr) {
    if (vr >= GAIT_VR_PARAM0 && vr < GAIT_VR_PARAM0 + GAIT_N_PARAMS) return (int)(vr - GAIT_VR_PARAM0);
    return -1;
}

static GmStatus gm_get_real(GaitModel *m, const char *fn, uint32_t vr, double *value) {
    const GaitSample *o;
    int pi = param_index(vr);
    if (gm_check(m, fn, GM_INIT | GM_STEP | GM_TERMINATED | GM_FAILED)) return GM_ERROR;
    if (vr == GAIT_VR_SPEED) { *value = m->d.speed; return GM_OK; }
    if (pi >= 0) {
        if (GAIT_PARAM_INFO[pi].is_boolean) return bad_vr(m, fn, vr, "Real");
        *value = m->d.params[pi];
        return GM_OK;
    }
    if (vr < GAIT_VR_Q || vr > GAIT_VR_DUTY) return bad_vr(m, fn, vr, "Real");
    if (gm_outputs(m, fn, &o)) return GM_ERROR;
    if (vr < GAIT_VR_QDOT) *value = o->q[vr - GAIT_VR_Q];
    else if (vr < GAIT_VR_LIKELIHOOD) *value = o->qdot[vr - GAIT_VR_QDOT];
    else if (vr < GAIT_VR_OFFSET) *value = o->likelihoods[vr - GAIT_VR_LIKELIHOOD];
    else if (vr < GAIT_VR_PHI) *value = o->offsets[vr - GAIT_VR_OFFSET];
    else if (vr < GAIT_VR_T_CYCLE) *value = o->phases[vr - GAIT_VR_PHI];
    else if (vr == GAIT_VR_T_CYCLE) *value = o->t_cycle;
    else *value = o->duty;
    return GM_OK;
}

static GmStatus gm_set_real(GaitModel *m, const char *fn, uint32_t vr, double value) {
    char v[40], w[40], msg[512];
    int pi = param_index(vr);
    v[0] = '\0';
    if (!isfinite(value) || value < 0.0 || value > m->d.params[GP_max_speed])
        gait_format_float(value, v, sizeof v); /* only messages need it: keep the hot path cheap */
    if (vr == GAIT_VR_SPEED) {
        double vmax = m->d.params[GP_max_speed];
        if (gm_check(m, fn, GM_INSTANTIATED | GM_INIT | GM_STEP)) return GM_ERROR;
        if (!isfinite(value))
            return gm_fail(m, "%s: speed command at sample %lld = %s m/s is invalid: it must be a finite number", fn,
                           (long long)m->d.n, v);
        m->d.speed = value;
        m->cur_valid = 0;
        if (value < 0.0 && !m->d.warned_neg) { /* warn once per kind, as TrajectoryGenerator does */
            m->d.warned_neg = 1;
            gm_log(m, GM_WARNING, "logStatusWarning", "%s: negative speed command %s m/s clamped to 0", fn, v);
            return GM_WARNING;
        }
        if (value > vmax && !m->d.warned_max) {
            m->d.warned_max = 1;
            gait_format_float(vmax, w, sizeof w);
            gm_log(m, GM_WARNING, "logStatusWarning", "%s: speed command %s m/s above max_speed = %s m/s clamped to it",
                   fn, v, w);
            return GM_WARNING;
        }
        return GM_OK;
    }
    if (pi < 0 || GAIT_PARAM_INFO[pi].is_boolean) {
        if (gm_check(m, fn, GM_INSTANTIATED | GM_INIT | GM_STEP)) return GM_ERROR;
        if (vr >= GAIT_VR_Q && vr <= GAIT_VR_DUTY)
            return gm_fail(m, "%s: value reference %u is an output and cannot be set", fn, (unsigned)vr);
        return bad_vr(m, fn, vr, "settable Real");
    }
    /* the state first: in the error state "illegal call sequence", not "fixed parameter" */
    if (gm_check(m, fn, GM_INSTANTIATED | GM_INIT | GM_STEP)) return GM_ERROR;
    if (!GAIT_PARAM_INFO[pi].is_tunable && !(m->d.mode & (GM_INSTANTIATED | GM_INIT))) {
        return gm_fail(m, "%s: parameter '%s' is fixed and cannot be set in state %s (only before or during "
                          "initialization)", fn, GAIT_PARAM_INFO[pi].name, gm_mode_name(m->d.mode));
    }
    if (!isfinite(value))
        return gm_fail(m, "%s: parameter '%s' = %s is invalid: must be finite (not NaN or infinite)", fn,
                       GAIT_PARAM_INFO[pi].name, v);
    if (m->d.mode == GM_STEP) { /* a tunable change must leave a valid set, checked now */
        double cand[GAIT_N_PARAMS];
        memcpy(cand, m->d.params, sizeof cand);
        cand[pi] = value;
        if (gait_validate(cand, msg, sizeof msg)) return gm_fail(m, "%s: %s", fn, msg);
    }
    m->d.params[pi] = value;
    m->compiled = 0;
    m->cur_valid = 0;
    return GM_OK;
}

static GmStatus gm_get_bool(GaitModel *m, const char *fn, uint32_t vr, int *value) {
    const GaitSample *o;
    int pi = param_index(vr);
    if (gm_check(m, fn, GM_INIT | GM_STEP | GM_TERMINATED | GM_FAILED)) return GM_ERROR;
    if (pi >= 0 && GAIT_PARAM_INFO[pi].is_boolean) {
        *value = m->d.params[pi] != 0.0;
        return GM_OK;
    }
    if (vr == GAIT_VR_OUTPUT_DELAY) {
        *value = m->d.output_delay;
        return GM_OK;
    }
    if (vr < GAIT_VR_STANCE || vr >= GAIT_VR_STANCE + GAIT_N_LEGS) return bad_vr(m, fn, vr, "Boolean");
    if (gm_outputs(m, fn, &o)) return GM_ERROR;
    *value = o->stance[vr - GAIT_VR_STANCE];
    return GM_OK;
}

static GmStatus gm_set_bool(GaitModel *m, const char *fn, uint32_t vr, int value) {
    int pi = param_index(vr);
    if (gm_check(m, fn, GM_INSTANTIATED | GM_INIT | GM_STEP)) return GM_ERROR;
    if (vr == GAIT_VR_OUTPUT_DELAY) {
        if (!(m->d.mode & (GM_INSTANTIATED | GM_INIT)))
            return gm_fail(m, "%s: parameter 'output_delay' is fixed and cannot be set in state %s (only before or "
                              "during initialization)", fn, gm_mode_name(m->d.mode));
        if (GAIT_OUTPUT_DELAY_LOCKED && !value) /* the model description promises no feedthrough */
            return gm_fail(m, "%s: parameter 'output_delay' = false is invalid: this FMU's ModelStructure declares no "
                              "direct feedthrough, so it must stay true (build the FMU without output delay for "
                              "feedthrough)", fn);
        m->d.output_delay = value ? 1 : 0;
        m->cur_valid = 0;
        return GM_OK;
    }
    if (pi < 0 || !GAIT_PARAM_INFO[pi].is_boolean) {
        if (vr >= GAIT_VR_STANCE && vr < GAIT_VR_STANCE + GAIT_N_LEGS)
            return gm_fail(m, "%s: value reference %u is an output and cannot be set", fn, (unsigned)vr);
        return bad_vr(m, fn, vr, "settable Boolean");
    }
    if (!GAIT_PARAM_INFO[pi].is_tunable && !(m->d.mode & (GM_INSTANTIATED | GM_INIT)))
        return gm_fail(m, "%s: parameter '%s' is fixed and cannot be set in state %s (only before or during "
                          "initialization)", fn, GAIT_PARAM_INFO[pi].name, gm_mode_name(m->d.mode));
    m->d.params[pi] = value ? 1.0 : 0.0;
    m->compiled = 0;
    m->cur_valid = 0;
    return GM_OK;
}

static GmStatus gm_do_step(GaitModel *m, const char *fn, double t, double h) {
    char a[40], b[40];
    double T, end, idx, hi, lo;
    int64_t target;
    if (gm_check(m, fn, GM_STEP)) return GM_ERROR;
    if (ensure_compiled(m, fn)) return GM_ERROR;
    T = m->c.sample_period;
    if (!isfinite(t)) {
        gait_format_float(t, a, sizeof a);
        return gm_fail(m, "%s: currentCommunicationPoint = %s s is invalid: it must be finite", fn, a);
    }
    if (!(isfinite(h) && h >= 0.0)) {
        gait_format_float(h, b, sizeof b);
        return gm_fail(m, "%s: communicationStepSize = %s s is invalid: it must be finite and >= 0", fn, b);
    }
    if (fabs(t - m->d.time) > GM_SYNC_TOL * T) {
        gait_format_float(t, a, sizeof a);
        gait_format_float(m->d.time, b, sizeof b);
        return gm_fail(m, "%s: currentCommunicationPoint = %s s does not match the FMU's time %s s", fn, a, b);
    }
    end = t + h;
    lo = m->d.clock_lo;
    if (m->d.has_stop && end > m->d.t_stop + GM_SYNC_TOL * T) {
        gait_format_float(end, a, sizeof a);
        gait_format_float(m->d.t_stop, b, sizeof b);
        return gm_fail(m, "%s: step to %s s goes beyond stopTime = %s s", fn, a, b);
    }
    /* the sample clock advances by h exactly as summed, whatever the host's t + h rounds to */
    {
        double s_ = m->d.clock_hi + h;
        if (fabs(m->d.clock_hi) >= h) lo += (m->d.clock_hi - s_) + h; /* Neumaier's compensation */
        else lo += (h - s_) + m->d.clock_hi;
        hi = s_;
    }
    idx = (hi + lo) / T;
    if (!(idx < GM_MAX_SAMPLES)) {
        gait_format_float(end, a, sizeof a);
        return gm_fail(m, "%s: step to %s s is more than 2^52 sample periods after startTime", fn, a);
    }
    /* commit every sample instant k T in [c, c + h) of the sample clock (snapped), each from the input
     * held since the last set */
    target = (int64_t)gait_ceil(idx - GM_INSTANT_TOL);
    {
        double u = clamped_speed(m);
        /* the outputs read at t were sample n: commit them instead of recomputing (not under output_delay,
         * where what was read is sample n - 1) */
        if (m->cur_valid && m->d.at_instant && !m->d.output_delay && m->d.n < target) {
            m->d.last = m->cur;
            m->d.st = m->cur_next;
            m->d.n++;
        }
        while (m->d.n < target) {
            GaitState next;
            gait_sample(&m->c, &m->d.st, u, &m->d.last, &next);
            m->d.st = next;
            m->d.n++;
        }
    }
    m->d.time = end;
    m->d.clock_hi = hi;
    m->d.clock_lo = lo;
    m->d.at_instant = fabs(idx - (double)m->d.n) <= GM_INSTANT_TOL;
    m->cur_valid = 0;
    return GM_OK;
}

static GmStatus gm_store(GaitModel *m, const char *fn, GmSnapshot *s) {
    if (gm_check(m, fn, GM_INSTANTIATED | GM_INIT | GM_STEP | GM_TERMINATED)) return GM_ERROR;
    s->magic = GM_SNAPSHOT_MAGIC;
    s->d = m->d;
    return GM_OK;
}

static GmStatus gm_restore(GaitModel *m, const char *fn, const GmSnapshot *s) {
    if (!s || s->magic != GM_SNAPSHOT_MAGIC) return gm_fail(m, "%s: the FMU state is not one of this FMU's", fn);
    m->d = s->d;
    m->compiled = 0;
    m->cur_valid = 0;
    return GM_OK;
}

/* ---- serialised layout ------------------------------------------------------------------------
 * magic[8] "QGaitFMU" | u32 version | u32 total size | u32 GAIT_N_PARAMS | u32 0 |
 * u32 mode, has_stop, at_instant, warned_neg, warned_max | i64 n |
 * f64 params[GAIT_N_PARAMS], speed, t_start, t_stop, time, phase, last_speed, filter_speed, filter_accel |
 * f64 last.q[12], qdot[12], likelihoods[5], offsets[4], phases[4], t_cycle, duty, rate, speed |
 * u8 last.stance[4] | u32 output_delay | f64 clock_hi, clock_lo |
 * u64 FNV-1a 64 of every byte before it. All integers little-endian. Version 2 appended
 * output_delay and the sample clock; version 1 states are refused (their clock is unknown). */
#define GM_SER_VERSION 2u
#define GM_SER_DOUBLES (GAIT_N_PARAMS + 8 + 12 + 12 + 5 + 4 + 4 + 4)
#define GM_SER_SIZE (8 + 4 * 4 + 5 * 4 + 8 + 8 * GM_SER_DOUBLES + 4 + 4 + 16 + 8)
static const unsigned char GM_SER_MAGIC[8] = {'Q', 'G', 'a', 'i', 't', 'F', 'M', 'U'};

static size_t gm_serialized_size(void) { return GM_SER_SIZE; }

static uint64_t fnv1a(const unsigned char *p, size_t n) {
    uint64_t h = 14695981039346656037ULL;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

typedef struct {
    unsigned char *p;
    const unsigned char *q;
    size_t pos;
} Cursor;

static void put_u64(Cursor *c, uint64_t v) {
    int i;
    for (i = 0; i < 8; i++) c->p[c->pos++] = (unsigned char)(v >> (8 * i));
}
static void put_u32(Cursor *c, uint32_t v) {
    int i;
    for (i = 0; i < 4; i++) c->p[c->pos++] = (unsigned char)(v >> (8 * i));
}
static void put_f64(Cursor *c, double x) {
    uint64_t v;
    memcpy(&v, &x, sizeof v);
    put_u64(c, v);
}
static uint64_t get_u64(Cursor *c) {
    uint64_t v = 0;
    int i;
    for (i = 0; i < 8; i++) v |= (uint64_t)c->q[c->pos++] << (8 * i);
    return v;
}
static uint32_t get_u32(Cursor *c) {
    uint32_t v = 0;
    int i;
    for (i = 0; i < 4; i++) v |= (uint32_t)c->q[c->pos++] << (8 * i);
    return v;
}
static double get_f64(Cursor *c) {
    uint64_t v = get_u64(c);
    double x;
    memcpy(&x, &v, sizeof x);
    return x;
}

/* The doubles of GmData in serialised order: one list for writing and reading. */
static void data_doubles(GmData *d, double **out) {
    int i, k = 0;
    for (i = 0; i < GAIT_N_PARAMS; i++) out[k++] = &d->params[i];
    out[k++] = &d->speed;
    out[k++] = &d->t_start;
    out[k++] = &d->t_stop;
    out[k++] = &d->time;
    out[k++] = &d->st.phase;
    out[k++] = &d->st.last_speed;
    out[k++] = &d->st.filter_speed;
    out[k++] = &d->st.filter_accel;
    for (i = 0; i < 12; i++) out[k++] = &d->last.q[i];
    for (i = 0; i < 12; i++) out[k++] = &d->last.qdot[i];
    for (i = 0; i < 5; i++) out[k++] = &d->last.likelihoods[i];
    for (i = 0; i < 4; i++) out[k++] = &d->last.offsets[i];
    for (i = 0; i < 4; i++) out[k++] = &d->last.phases[i];
    out[k++] = &d->last.t_cycle;
    out[k++] = &d->last.duty;
    out[k++] = &d->last.rate;
    out[k++] = &d->last.speed;
}

static GmStatus gm_serialize(GaitModel *m, const char *fn, const GmSnapshot *s, unsigned char *buf, size_t size) {
    double *dp[GM_SER_DOUBLES];
    GmData d;
    Cursor c;
    int i;
    if (!s || s->magic != GM_SNAPSHOT_MAGIC) return gm_fail(m, "%s: the FMU state is not one of this FMU's", fn);
    if (!buf || size < GM_SER_SIZE)
        return gm_fail(m, "%s: buffer of %lu bytes is too small: the serialized state needs %lu", fn,
                       (unsigned long)size, (unsigned long)GM_SER_SIZE);
    d = s->d;
    c.p = buf;
    c.q = buf;
    c.pos = 0;
    memcpy(buf, GM_SER_MAGIC, 8);
    c.pos = 8;
    put_u32(&c, GM_SER_VERSION);
    put_u32(&c, (uint32_t)GM_SER_SIZE);
    put_u32(&c, (uint32_t)GAIT_N_PARAMS);
    put_u32(&c, 0u);
    put_u32(&c, d.mode);
    put_u32(&c, (uint32_t)d.has_stop);
    put_u32(&c, (uint32_t)d.at_instant);
    put_u32(&c, (uint32_t)d.warned_neg);
    put_u32(&c, (uint32_t)d.warned_max);
    put_u64(&c, (uint64_t)d.n);
    data_doubles(&d, dp);
    for (i = 0; i < GM_SER_DOUBLES; i++) put_f64(&c, *dp[i]);
    for (i = 0; i < 4; i++) c.p[c.pos++] = (unsigned char)(d.last.stance[i] ? 1 : 0);
    put_u32(&c, (uint32_t)d.output_delay);
    put_f64(&c, d.clock_hi);
    put_f64(&c, d.clock_lo);
    put_u64(&c, fnv1a(buf, c.pos));
    return GM_OK;
}

static int flag_ok(uint32_t v) { return v == 0u || v == 1u; }

static GmStatus gm_deserialize(GaitModel *m, const char *fn, const unsigned char *buf, size_t size, GmSnapshot *s) {
    double *dp[GM_SER_DOUBLES];
    char msg[512];
    GmData d;
    Cursor c;
    uint32_t u[5];
    int i;
    const char *why = NULL;
    if (!buf) return gm_fail(m, "%s: serialized state rejected: NULL buffer", fn);
    if (size < 24 || memcmp(buf, GM_SER_MAGIC, 8) != 0)
        return gm_fail(m, "%s: serialized state rejected: not a QuadrupedGait state (bad magic or too short)", fn);
    c.p = NULL;
    c.q = buf;
    c.pos = 8;
    if (get_u32(&c) != GM_SER_VERSION) return gm_fail(m, "%s: serialized state rejected: unsupported version", fn);
    if (get_u32(&c) != GM_SER_SIZE || size != GM_SER_SIZE)
        return gm_fail(m, "%s: serialized state rejected: size %lu bytes, expected %lu", fn, (unsigned long)size,
                       (unsigned long)GM_SER_SIZE);
    if (get_u32(&c) != GAIT_N_PARAMS) return gm_fail(m, "%s: serialized state rejected: parameter count differs", fn);
    (void)get_u32(&c);
    c.pos = GM_SER_SIZE - 8;
    if (get_u64(&c) != fnv1a(buf, GM_SER_SIZE - 8))
        return gm_fail(m, "%s: serialized state rejected: checksum mismatch (corrupted data)", fn);
    c.pos = 24;
    memset(&d, 0, sizeof d);
    for (i = 0; i < 5; i++) u[i] = get_u32(&c);
    d.mode = u[0];
    d.has_stop = (int32_t)u[1];
    d.at_instant = (int32_t)u[2];
    d.warned_neg = (int32_t)u[3];
    d.warned_max = (int32_t)u[4];
    d.n = (int64_t)get_u64(&c);
    data_doubles(&d, dp);
    for (i = 0; i < GM_SER_DOUBLES; i++) *dp[i] = get_f64(&c);
    for (i = 0; i < 4; i++) d.last.stance[i] = c.q[c.pos++];
    d.output_delay = (int32_t)get_u32(&c);
    d.clock_hi = get_f64(&c);
    d.clock_lo = get_f64(&c);
    /* value ranges: a state with a valid checksum may still not be one this FMU can produce */
    if (!flag_ok((uint32_t)d.output_delay) || (GAIT_OUTPUT_DELAY_LOCKED && !d.output_delay)) why = "output_delay";
    else if (!isfinite(d.clock_hi) || !isfinite(d.clock_lo) || d.clock_hi < 0.0 ||
             fabs(d.clock_lo) > 1e-6 * (1.0 + d.clock_hi)) /* lo holds the summed round-off */
        why = "sample clock";
    else if (!(d.mode == GM_INSTANTIATED || d.mode == GM_INIT || d.mode == GM_STEP || d.mode == GM_TERMINATED))
        why = "mode";
    else if (!flag_ok(u[1]) || !flag_ok(u[2]) || !flag_ok(u[3]) || !flag_ok(u[4])) why = "flags";
    else if (d.n < 0 || (double)d.n >= GM_MAX_SAMPLES) why = "sample counter";
    else if (!isfinite(d.speed) || !isfinite(d.t_start) || !isfinite(d.t_stop) || !isfinite(d.time)) why = "times";
    else if (!(d.st.phase >= 0.0 && d.st.phase < 1.0)) why = "phase";
    else if (!(isnan(d.st.last_speed) || isfinite(d.st.last_speed)) || isinf(d.st.filter_speed) ||
             !isfinite(d.st.filter_accel))
        why = "speed state";
    for (i = 0; i < 4 && !why; i++)
        if (d.last.stance[i] != 0 && d.last.stance[i] != 1) why = "stance flags";
    for (i = 0; i < GM_SER_DOUBLES && !why; i++) {
        if (dp[i] == &d.last.t_cycle) {
            if (isnan(*dp[i])) why = "outputs";
        } else if (dp[i] == &d.st.last_speed || dp[i] == &d.st.filter_speed) {
            continue;
        } else if (!isfinite(*dp[i])) {
            why = "non-finite value";
        }
    }
    if (why) return gm_fail(m, "%s: serialized state rejected: %s out of range", fn, why);
    if (d.mode == GM_STEP || d.mode == GM_TERMINATED) {
        double T, idx;
        if (gait_validate(d.params, msg, sizeof msg)) return gm_fail(m, "%s: serialized state rejected: %s", fn, msg);
        T = d.params[GP_sample_period];
        idx = (d.clock_hi + d.clock_lo) / T;
        if ((double)d.n != gait_ceil(idx - GM_INSTANT_TOL) || d.at_instant != (fabs(idx - (double)d.n) <= GM_INSTANT_TOL))
            return gm_fail(m, "%s: serialized state rejected: sample counter does not match its time", fn);
    } else if (d.n != 0 || !d.at_instant) {
        return gm_fail(m, "%s: serialized state rejected: samples committed before initialization", fn);
    }
    s->magic = GM_SNAPSHOT_MAGIC;
    s->d = d;
    return GM_OK;
}
#else
typedef int gait_model_c_is_compiled_by_the_fmi_glue; /* ISO C forbids an empty translation unit */
#endif
