/* C99 port of drake_gait/core (equations.py, generator.py, params.validate): the model math only.
 *
 * No FMI types here and no global state: every function works on caller-owned structs, so any
 * number of instances can run side by side. The Python core is the reference; each function
 * below names the Python function it mirrors, and keeps its IEEE operation order so that the
 * phase state agrees bit for bit and every output to round-off of the libm functions.
 */
#ifndef GAIT_CORE_H
#define GAIT_CORE_H

#include <stddef.h>

/* Every function of the model is internal to the translation unit of its FMI glue:
 * fmi2_functions.c and fmi3_functions.c #include gait_params.c, gait_core.c and gait_model.c,
 * so a library (or a static link of several FMUs, or both FMI versions in one binary) holds no
 * global symbol but the fmi2* / fmi3* functions (docs/fmu.md, "One translation unit"). */
#define GAIT_INTERNAL static

#include "gait_params.h" /* generated from parameter_specs(): indices, defaults, names */

#define GAIT_N_JOINTS 12
#define GAIT_N_LEGS 4
#define GAIT_N_GAITS 5

/* equations.CompiledParams plus the scalars the equations read, built once per parameter set. */
typedef struct {
    double offset[GAIT_N_JOINTS], scaled_offset[GAIT_N_JOINTS], a1[GAIT_N_JOINTS];
    double phase1[GAIT_N_JOINTS], a2[GAIT_N_JOINTS], phase2[GAIT_N_JOINTS];
    int is_front[GAIT_N_JOINTS];
    double offsets[GAIT_N_GAITS][GAIT_N_LEGS], cos_offsets[GAIT_N_GAITS][GAIT_N_LEGS];
    double sin_offsets[GAIT_N_GAITS][GAIT_N_LEGS];
    double v_start_bl[GAIT_N_GAITS], v_end_bl[GAIT_N_GAITS];
    double rise_slope[GAIT_N_GAITS], rise_icpt[GAIT_N_GAITS], fall_slope[GAIT_N_GAITS], fall_icpt[GAIT_N_GAITS];
    double q_front, q_hind, sensitivity, swing_time, stance_stride, body_length, sample_period, max_speed;
    double tau; /* speed_filter_time_constant */
    double mat[4]; /* generator.smoother_matrix(tau, T) when tau > 0 */
    int circular_blend, smooth_kernel;
} GaitCompiled;

/* generator.GeneratorState without the step counter (the FMU layer owns that). */
typedef struct {
    double phase;        /* master cycle phase p_k in [0, 1) */
    double last_speed;   /* v_{k-1}; NaN before the first sample */
    double filter_speed; /* smoother state v at t_k; NaN until the first command */
    double filter_accel; /* smoother state dv/dt at t_k */
} GaitState;

/* generator.GaitSample (arrays in JOINT_NAMES / LEGS / GAITS order). */
typedef struct {
    double q[GAIT_N_JOINTS], qdot[GAIT_N_JOINTS];
    double likelihoods[GAIT_N_GAITS];
    double offsets[GAIT_N_LEGS], phases[GAIT_N_LEGS];
    int stance[GAIT_N_LEGS];
    double t_cycle, duty, rate;
    double speed; /* the speed the equations used (clamped, smoothed) */
} GaitSample;

/* params.validate: 0 if p is valid, else 1 with the Python ParameterError text in msg. */
GAIT_INTERNAL int gait_validate(const double p[GAIT_N_PARAMS], char *msg, size_t msg_len);

/* CompiledParams.build (p must be valid). */
GAIT_INTERNAL void gait_compile(const double p[GAIT_N_PARAMS], GaitCompiled *c);

/* GeneratorState() */
GAIT_INTERNAL void gait_state_init(GaitState *s);

/* equations.evaluate for one sample. */
GAIT_INTERNAL void gait_evaluate(const GaitCompiled *c, double master, double v, double vdot, GaitSample *out);

/* TrajectoryGenerator._sample: sample k from state s and the clamped command u; writes the state
 * of k + 1 to next unless next is NULL (a peek). */
GAIT_INTERNAL void gait_sample(const GaitCompiled *c, const GaitState *s, double u, GaitSample *out, GaitState *next);

/* Python's repr(float), so error messages read exactly as the core's. */
GAIT_INTERNAL void gait_format_float(double x, char *buf, size_t len);

#endif
