/* The FMU's model instance, independent of the FMI version: state machine, variable access by
 * value reference, the sampled-system stepping rule and the FMU-state (de)serialisation. The
 * thin fmi2_functions.c / fmi3_functions.c map the FMI calls onto these functions (the split
 * modelica/Reference-FMUs makes between its model code and its FMI glue). */
#ifndef GAIT_MODEL_H
#define GAIT_MODEL_H

#include <stddef.h>
#include <stdint.h>

#include "gait_core.h"

/* Numerically equal to fmi2Status and fmi3Status. */
typedef enum { GM_OK = 0, GM_WARNING = 1, GM_DISCARD = 2, GM_ERROR = 3, GM_FATAL = 4 } GmStatus;

typedef enum {
    GM_INSTANTIATED = 1,
    GM_INIT = 2,
    GM_STEP = 4,
    GM_TERMINATED = 8,
    GM_FAILED = 16 /* after an error: only getters, reset, free and restoring a saved state */
} GmMode;

typedef void (*GmLogFn)(void *glue, GmStatus status, const char *category, const char *message);

/* Everything an FMU state holds: plain values, no pointers. */
typedef struct {
    uint32_t mode;
    double params[GAIT_N_PARAMS];
    double speed; /* the input as set (before clamping) */
    double t_start, t_stop;
    int32_t has_stop;
    double time;  /* the last communication point, as the host computed it (checked by doStep) */
    /* The sample clock: the sum of all communication step sizes since t_start, compensated
     * (Neumaier), so that it stays within a few ulp of the exact sum however many steps a host
     * takes; sample instants are found on it, not on the host's accumulated time. */
    double clock_hi, clock_lo;
    int64_t n;    /* samples committed; sample n sits at t_start + n T */
    GaitState st; /* state of sample n */
    GaitSample last; /* outputs of sample n - 1 (shown between sample instants) */
    int32_t at_instant; /* time is sample n's instant: outputs are computed from the current input */
    int32_t warned_neg, warned_max;
    int32_t output_delay; /* the FMU-only parameter: outputs show sample n - 1 at t_n (no feedthrough) */
} GmData;

typedef struct {
    GmData d;
    /* derived from d, rebuilt on demand */
    GaitCompiled c;
    int compiled;
    GaitSample cur;     /* sample n from the current input (valid while cur_valid) */
    GaitState cur_next; /* and the state it leads to: doStep commits it without recomputing */
    int cur_valid;
    /* the host's, not part of an FMU state */
    GmLogFn log;
    void *glue;
    int debug_logging;
} GaitModel;

GAIT_INTERNAL void gm_init(GaitModel *m, GmLogFn log, void *glue, int debug_logging);
GAIT_INTERNAL void gm_reset(GaitModel *m);

/* Log an error, enter GM_FAILED, return GM_ERROR. */
GAIT_INTERNAL GmStatus gm_fail(GaitModel *m, const char *fmt, ...);
GAIT_INTERNAL void gm_log(GaitModel *m, GmStatus status, const char *category, const char *fmt, ...);
/* GM_OK if m->d.mode is in allowed (a mask of GmMode), else gm_fail naming the function. */
GAIT_INTERNAL GmStatus gm_check(GaitModel *m, const char *fn, unsigned allowed);
GAIT_INTERNAL const char *gm_mode_name(uint32_t mode);

/* fmi*SetDebugLogging: unknown categories are ignored with a warning, the instance stays usable. */
GAIT_INTERNAL GmStatus gm_set_debug_logging(GaitModel *m, const char *fn, int on, size_t n, const char *const cats[]);

GAIT_INTERNAL GmStatus gm_setup(GaitModel *m, const char *fn, double start, int has_stop, double stop);
GAIT_INTERNAL GmStatus gm_enter_init(GaitModel *m, const char *fn);
GAIT_INTERNAL GmStatus gm_exit_init(GaitModel *m, const char *fn);
GAIT_INTERNAL GmStatus gm_terminate(GaitModel *m, const char *fn);

/* Scalar access by value reference. A Real vr covers the input, the Real outputs and the Real
 * parameters; a Boolean vr the stance flags and the Boolean parameters. */
GAIT_INTERNAL GmStatus gm_get_real(GaitModel *m, const char *fn, uint32_t vr, double *value);
GAIT_INTERNAL GmStatus gm_set_real(GaitModel *m, const char *fn, uint32_t vr, double value);
GAIT_INTERNAL GmStatus gm_get_bool(GaitModel *m, const char *fn, uint32_t vr, int *value);
GAIT_INTERNAL GmStatus gm_set_bool(GaitModel *m, const char *fn, uint32_t vr, int value);
/* The outputs at the current communication point (lazily computed at a sample instant). */
GAIT_INTERNAL GmStatus gm_outputs(GaitModel *m, const char *fn, const GaitSample **out);

GAIT_INTERNAL GmStatus gm_do_step(GaitModel *m, const char *fn, double t, double h);

/* FMU states: a heap copy of GmData behind a magic tag (so a foreign pointer is refused). */
typedef struct {
    uint64_t magic;
    GmData d;
} GmSnapshot;
#define GM_SNAPSHOT_MAGIC 0x51474149545354ULL /* "QGAITST" */
GAIT_INTERNAL GmStatus gm_store(GaitModel *m, const char *fn, GmSnapshot *s);
GAIT_INTERNAL GmStatus gm_restore(GaitModel *m, const char *fn, const GmSnapshot *s);

/* The serialised layout (little-endian, versioned, checksummed); see docs/fmu.md. */
GAIT_INTERNAL size_t gm_serialized_size(void);
GAIT_INTERNAL GmStatus gm_serialize(GaitModel *m, const char *fn, const GmSnapshot *s, unsigned char *buf, size_t size);
GAIT_INTERNAL GmStatus gm_deserialize(GaitModel *m, const char *fn, const unsigned char *buf, size_t size, GmSnapshot *s);

#endif
