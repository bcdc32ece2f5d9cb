/* FMI 2.0 Co-Simulation glue over gait_model.c: argument checks and type mapping only. The fmi2*
 * functions are the only global symbols (FMI2_Export = default visibility unless
 * FMI2_FUNCTION_PREFIX is defined; the model below is static). */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* The model is part of this translation unit, so that its functions and tables are static: the
 * only global symbols are the fmi2* functions (prefixed under FMI2_FUNCTION_PREFIX), and the
 * FMI 2 and FMI 3 glue link into one binary, each with its own copy (docs/fmu.md). */
#define GAIT_AMALGAMATION
#include "gait_params.c"
#include "gait_math.c"
#include "gait_core.c"
#include "gait_model.c"

typedef struct {
    GaitModel m;
    fmi2CallbackFunctions cb;
    int own_alloc; /* allocated with calloc because the host gave no allocateMemory */
    char name[128];
} Inst;

static void log_fmi2(void *glue, GmStatus status, const char *category, const char *message) {
    /* An FMI 2 message is a printf format for the host: a '%' echoed from an argument (a log
     * category, say) must not make the host read variadic arguments that were never passed. */
    char esc[1600];
    size_t i = 0, j = 0;
    Inst *s = (Inst *)glue;
    if (!s->cb.logger) return;
    for (; message[i] && j + 2 < sizeof esc; i++) {
        if (message[i] == '%') esc[j++] = '%';
        esc[j++] = message[i];
    }
    esc[j] = '\0';
    s->cb.logger(s->cb.componentEnvironment, s->name, (fmi2Status)status, category, esc);
}

static void *alloc_mem(const fmi2CallbackFunctions *cb, size_t size) {
    if (cb && cb->allocateMemory) return cb->allocateMemory(1, size);
    return calloc(1, size);
}

static void free_mem(const fmi2CallbackFunctions *cb, void *p) {
    if (!p) return;
    if (cb && cb->allocateMemory && cb->freeMemory) cb->freeMemory(p);
    else if (!(cb && cb->allocateMemory)) free(p);
}

#define INST(fn)                                  \
    Inst *s = (Inst *)c;                          \
    GaitModel *m;                                 \
    if (!s) return fmi2Error;                     \
    m = &s->m;                                    \
    (void)m

#define NEED(ptr, fn, what)                                                            \
    do {                                                                               \
        if (!(ptr)) return (fmi2Status)gm_fail(m, "%s: argument %s is NULL", fn, what); \
    } while (0)

static fmi2Status worst(fmi2Status a, fmi2Status b) { return a > b ? a : b; }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    INST("fmi2SetDebugLogging");
    return (fmi2Status)gm_set_debug_logging(m, "fmi2SetDebugLogging", loggingOn ? 1 : 0, nCategories, categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Inst *s;
    const char *name = instanceName ? instanceName : "";
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions) return NULL;
    if (fmuType != fmi2CoSimulation || !instanceName || !fmuGUID || strcmp(fmuGUID, GAIT_INSTANTIATION_TOKEN) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              fmuType != fmi2CoSimulation ? "fmi2Instantiate: this FMU supports Co-Simulation only"
                              : !instanceName             ? "fmi2Instantiate: instanceName is NULL"
                                                          : "fmi2Instantiate: wrong GUID (not this FMU's model description)");
        return NULL;
    }
    s = (Inst *)alloc_mem(functions, sizeof(Inst));
    if (!s) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(s, 0, sizeof *s);
    s->cb = *functions;
    s->own_alloc = functions->allocateMemory == NULL;
    strncpy(s->name, name, sizeof s->name - 1);
    gm_init(&s->m, log_fmi2, s, loggingOn ? 1 : 0);
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    Inst *s = (Inst *)c;
    fmi2CallbackFunctions cb;
    if (!s) return;
    cb = s->cb;
    if (s->own_alloc) free(s);
    else free_mem(&cb, s);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    INST("fmi2SetupExperiment");
    (void)toleranceDefined;
    (void)tolerance;
    return (fmi2Status)gm_setup(m, "fmi2SetupExperiment", startTime, stopTimeDefined ? 1 : 0, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    INST("fmi2EnterInitializationMode");
    return (fmi2Status)gm_enter_init(m, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    INST("fmi2ExitInitializationMode");
    return (fmi2Status)gm_exit_init(m, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c) {
    INST("fmi2Terminate");
    return (fmi2Status)gm_terminate(m, "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c) {
    INST("fmi2Reset");
    gm_reset(m);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    size_t i;
    INST("fmi2GetReal");
    if (nvr == 0) return fmi2OK;
    NEED(vr, "fmi2GetReal", "vr");
    NEED(value, "fmi2GetReal", "value");
    for (i = 0; i < nvr; i++)
        if (gm_get_real(m, "fmi2GetReal", vr[i], &value[i])) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    INST("fmi2GetInteger");
    (void)value;
    if (nvr == 0) return fmi2OK;
    NEED(vr, "fmi2GetInteger", "vr");
    return (fmi2Status)gm_fail(m, "fmi2GetInteger: value reference %u is not an Integer variable (this FMU has none)",
                               (unsigned)vr[0]);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    size_t i;
    int b = 0;
    INST("fmi2GetBoolean");
    if (nvr == 0) return fmi2OK;
    NEED(vr, "fmi2GetBoolean", "vr");
    NEED(value, "fmi2GetBoolean", "value");
    for (i = 0; i < nvr; i++) {
        if (gm_get_bool(m, "fmi2GetBoolean", vr[i], &b)) return fmi2Error;
        value[i] = b ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    INST("fmi2GetString");
    (void)value;
    if (nvr == 0) return fmi2OK;
    NEED(vr, "fmi2GetString", "vr");
    return (fmi2Status)gm_fail(m, "fmi2GetString: value reference %u is not a String variable (this FMU has none)",
                               (unsigned)vr[0]);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    size_t i;
    fmi2Status st = fmi2OK;
    INST("fmi2SetReal");
    if (nvr == 0) return fmi2OK;
    NEED(vr, "fmi2SetReal", "vr");
    NEED(value, "fmi2SetReal", "value");
    for (i = 0; i < nvr; i++) {
        GmStatus r = gm_set_real(m, "fmi2SetReal", vr[i], value[i]);
        if (r >= GM_ERROR) return fmi2Error;
        st = worst(st, (fmi2Status)r);
    }
    return st;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    INST("fmi2SetInteger");
    (void)value;
    if (nvr == 0) return fmi2OK;
    NEED(vr, "fmi2SetInteger", "vr");
    return (fmi2Status)gm_fail(m, "fmi2SetInteger: value reference %u is not an Integer variable (this FMU has none)",
                               (unsigned)vr[0]);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    size_t i;
    INST("fmi2SetBoolean");
    if (nvr == 0) return fmi2OK;
    NEED(vr, "fmi2SetBoolean", "vr");
    NEED(value, "fmi2SetBoolean", "value");
    for (i = 0; i < nvr; i++)
        if (gm_set_bool(m, "fmi2SetBoolean", vr[i], value[i] != fmi2False)) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    INST("fmi2SetString");
    (void)value;
    if (nvr == 0) return fmi2OK;
    NEED(vr, "fmi2SetString", "vr");
    return (fmi2Status)gm_fail(m, "fmi2SetString: value reference %u is not a String variable (this FMU has none)",
                               (unsigned)vr[0]);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    GmSnapshot *snap;
    INST("fmi2GetFMUstate");
    NEED(FMUstate, "fmi2GetFMUstate", "FMUstate");
    snap = (GmSnapshot *)*FMUstate;
    if (snap && snap->magic != GM_SNAPSHOT_MAGIC)
        return (fmi2Status)gm_fail(m, "fmi2GetFMUstate: *FMUstate is neither NULL nor one of this FMU's states");
    if (!snap) {
        snap = (GmSnapshot *)alloc_mem(&s->cb, sizeof(GmSnapshot));
        if (!snap) return (fmi2Status)gm_fail(m, "fmi2GetFMUstate: out of memory");
        if (gm_store(m, "fmi2GetFMUstate", snap)) {
            free_mem(&s->cb, snap);
            return fmi2Error;
        }
        *FMUstate = snap;
        return fmi2OK;
    }
    return (fmi2Status)gm_store(m, "fmi2GetFMUstate", snap);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    INST("fmi2SetFMUstate");
    NEED(FMUstate, "fmi2SetFMUstate", "FMUstate");
    return (fmi2Status)gm_restore(m, "fmi2SetFMUstate", (const GmSnapshot *)FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    GmSnapshot *snap;
    INST("fmi2FreeFMUstate");
    if (!FMUstate || !*FMUstate) return fmi2OK;
    snap = (GmSnapshot *)*FMUstate;
    if (snap->magic != GM_SNAPSHOT_MAGIC)
        return (fmi2Status)gm_fail(m, "fmi2FreeFMUstate: not one of this FMU's states");
    snap->magic = 0; /* a second free or a later use of this pointer is then detectable */
    free_mem(&s->cb, snap);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    INST("fmi2SerializedFMUstateSize");
    NEED(size, "fmi2SerializedFMUstateSize", "size");
    if (!FMUstate || ((GmSnapshot *)FMUstate)->magic != GM_SNAPSHOT_MAGIC)
        return (fmi2Status)gm_fail(m, "fmi2SerializedFMUstateSize: not one of this FMU's states");
    *size = gm_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    INST("fmi2SerializeFMUstate");
    return (fmi2Status)gm_serialize(m, "fmi2SerializeFMUstate", (const GmSnapshot *)FMUstate,
                                    (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    GmSnapshot *snap;
    INST("fmi2DeSerializeFMUstate");
    NEED(FMUstate, "fmi2DeSerializeFMUstate", "FMUstate");
    {
        /* like Get*FMUstate, a state of this FMU passed in is overwritten (fmpy passes one for re-use) */
        GmSnapshot tmp;
        if (gm_deserialize(m, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size, &tmp)) return fmi2Error;
        snap = (GmSnapshot *)*FMUstate;
        if (!snap || snap->magic != GM_SNAPSHOT_MAGIC) {
            snap = (GmSnapshot *)alloc_mem(&s->cb, sizeof(GmSnapshot));
            if (!snap) return (fmi2Status)gm_fail(m, "fmi2DeSerializeFMUstate: out of memory");
        }
        *snap = tmp;
        *FMUstate = snap;
        return fmi2OK;
    }
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    INST("fmi2GetDirectionalDerivative");
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return (fmi2Status)gm_fail(m, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative=false)");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    INST("fmi2SetRealInputDerivatives");
    (void)vr, (void)nvr, (void)order, (void)value;
    return (fmi2Status)gm_fail(m, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    INST("fmi2GetRealOutputDerivatives");
    (void)vr, (void)nvr, (void)order, (void)value;
    return (fmi2Status)gm_fail(m, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    INST("fmi2DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)gm_do_step(m, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    INST("fmi2CancelStep");
    return (fmi2Status)gm_fail(m, "fmi2CancelStep: illegal call sequence: fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s_, fmi2Status *value) {
    INST("fmi2GetStatus");
    (void)s_, (void)value;
    return (fmi2Status)gm_fail(m, "fmi2GetStatus: illegal call sequence: fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s_, fmi2Real *value) {
    INST("fmi2GetRealStatus");
    NEED(value, "fmi2GetRealStatus", "value");
    if (s_ != fmi2LastSuccessfulTime)
        return (fmi2Status)gm_fail(m, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
    if (gm_check(m, "fmi2GetRealStatus", GM_STEP | GM_TERMINATED | GM_FAILED)) return fmi2Error;
    *value = m->d.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s_, fmi2Integer *value) {
    INST("fmi2GetIntegerStatus");
    (void)s_, (void)value;
    return (fmi2Status)gm_fail(m, "fmi2GetIntegerStatus: no Integer status is available");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s_, fmi2Boolean *value) {
    INST("fmi2GetBooleanStatus");
    (void)s_, (void)value;
    return (fmi2Status)gm_fail(m, "fmi2GetBooleanStatus: no Boolean status is available (no early termination)");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s_, fmi2String *value) {
    INST("fmi2GetStringStatus");
    (void)s_, (void)value;
    return (fmi2Status)gm_fail(m, "fmi2GetStringStatus: no String status is available (fmi2DoStep never pends)");
}
