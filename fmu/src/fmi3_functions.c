/* FMI 3.0 Co-Simulation glue over gait_model.c (no event mode, no early return, no clocks).
 * Besides the scalar variables of the FMI 2 FMU it has the 12-element arrays q and qdot and the
 * independent variable time. Every fmi3 function is defined (importers bind them all); those
 * this FMU does not support return fmi3Error with a message. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

/* The model is part of this translation unit, so that its functions and tables are static: the
 * only global symbols are the fmi3* functions (prefixed under FMI3_FUNCTION_PREFIX), and the
 * FMI 2 and FMI 3 glue link into one binary, each with its own copy (docs/fmu.md). */
#define GAIT_AMALGAMATION
#include "gait_params.c"
#include "gait_math.c"
#include "gait_core.c"
#include "gait_model.c"

typedef struct {
    GaitModel m;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
} Inst;

static void log_fmi3(void *glue, GmStatus status, const char *category, const char *message) {
    Inst *s = (Inst *)glue;
    if (s->logger) s->logger(s->env, (fmi3Status)status, category, message);
}

#define INST()                \
    Inst *s = (Inst *)instance; \
    GaitModel *m;             \
    if (!s) return fmi3Error; \
    m = &s->m;                \
    (void)m

#define NEED(ptr, fn, what)                                                            \
    do {                                                                               \
        if (!(ptr)) return (fmi3Status)gm_fail(m, "%s: argument %s is NULL", fn, what); \
    } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    INST();
    return (fmi3Status)gm_set_debug_logging(m, "fmi3SetDebugLogging", loggingOn ? 1 : 0, nCategories, categories);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: this FMU supports Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Inst *s;
    const char *why = NULL;
    (void)resourcePath, (void)visible, (void)requiredIntermediateVariables, (void)intermediateUpdate;
    if (!instanceName) why = "fmi3InstantiateCoSimulation: instanceName is NULL";
    else if (!instantiationToken || strcmp(instantiationToken, GAIT_INSTANTIATION_TOKEN) != 0)
        why = "fmi3InstantiateCoSimulation: wrong instantiationToken (not this FMU's model description)";
    else if (eventModeUsed) why = "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no event mode";
    else if (earlyReturnAllowed)
        why = "fmi3InstantiateCoSimulation: earlyReturnAllowed = true, but this FMU never returns early";
    else if (nRequiredIntermediateVariables > 0)
        why = "fmi3InstantiateCoSimulation: this FMU provides no intermediate updates";
    if (why) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", why);
        return NULL;
    }
    s = (Inst *)calloc(1, sizeof(Inst));
    if (!s) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", "fmi3InstantiateCoSimulation: out of memory");
        return NULL;
    }
    s->env = instanceEnvironment;
    s->logger = logMessage;
    gm_init(&s->m, log_fmi3, s, loggingOn ? 1 : 0);
    return s;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU supports Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    INST();
    (void)toleranceDefined, (void)tolerance;
    if (gm_setup(m, "fmi3EnterInitializationMode", startTime, stopTimeDefined ? 1 : 0, stopTime)) return fmi3Error;
    return (fmi3Status)gm_enter_init(m, "fmi3EnterInitializationMode");
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    INST();
    return (fmi3Status)gm_exit_init(m, "fmi3ExitInitializationMode");
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    INST();
    return (fmi3Status)gm_fail(m, "fmi3EnterEventMode: illegal call sequence: this FMU has no event mode");
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    INST();
    return (fmi3Status)gm_terminate(m, "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    INST();
    gm_reset(m);
    return fmi3OK;
}

/* number of values a value reference stands for (0: not a Float64 variable) */
static size_t float64_size(uint32_t vr) {
    if (vr == GAIT_VR_Q_ARRAY || vr == GAIT_VR_QDOT_ARRAY) return GAIT_N_JOINTS;
    return 1;
}

static fmi3Status count_values(GaitModel *m, const char *fn, const fmi3ValueReference vr[], size_t nvr,
                               size_t nValues) {
    size_t i, total = 0;
    for (i = 0; i < nvr; i++) total += float64_size(vr[i]);
    if (total != nValues)
        return (fmi3Status)gm_fail(m, "%s: nValues = %lu, but the value references stand for %lu values", fn,
                                   (unsigned long)nValues, (unsigned long)total);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    const char *fn = "fmi3GetFloat64";
    size_t i, k = 0;
    INST();
    if (nValueReferences == 0) return fmi3OK;
    NEED(valueReferences, fn, "valueReferences");
    NEED(values, fn, "values");
    if (count_values(m, fn, valueReferences, nValueReferences, nValues)) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {
        uint32_t vr = valueReferences[i];
        if (vr == GAIT_VR_Q_ARRAY || vr == GAIT_VR_QDOT_ARRAY) {
            const GaitSample *o;
            if (gm_outputs(m, fn, &o)) return fmi3Error;
            memcpy(values + k, vr == GAIT_VR_Q_ARRAY ? o->q : o->qdot, GAIT_N_JOINTS * sizeof(double));
            k += GAIT_N_JOINTS;
        } else if (vr == GAIT_VR_TIME) {
            if (gm_check(m, fn, GM_INIT | GM_STEP | GM_TERMINATED | GM_FAILED)) return fmi3Error;
            values[k++] = m->d.time;
        } else {
            if (gm_get_real(m, fn, vr, &values[k++])) return fmi3Error;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    const char *fn = "fmi3SetFloat64";
    size_t i;
    fmi3Status st = fmi3OK;
    INST();
    if (nValueReferences == 0) return fmi3OK;
    NEED(valueReferences, fn, "valueReferences");
    NEED(values, fn, "values");
    if (count_values(m, fn, valueReferences, nValueReferences, nValues)) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {
        GmStatus r;
        uint32_t vr = valueReferences[i];
        if (vr == GAIT_VR_Q_ARRAY || vr == GAIT_VR_QDOT_ARRAY || vr == GAIT_VR_TIME)
            return (fmi3Status)gm_fail(m, "%s: value reference %u cannot be set", fn, (unsigned)vr);
        r = gm_set_real(m, fn, vr, values[i]);
        if (r >= GM_ERROR) return fmi3Error;
        if ((fmi3Status)r > st) st = (fmi3Status)r;
    }
    return st;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Boolean values[], size_t nValues) {
    const char *fn = "fmi3GetBoolean";
    size_t i;
    int b = 0;
    INST();
    if (nValueReferences == 0) return fmi3OK;
    NEED(valueReferences, fn, "valueReferences");
    NEED(values, fn, "values");
    if (nValues != nValueReferences)
        return (fmi3Status)gm_fail(m, "%s: nValues = %lu must equal nValueReferences = %lu", fn,
                                   (unsigned long)nValues, (unsigned long)nValueReferences);
    for (i = 0; i < nValueReferences; i++) {
        if (gm_get_bool(m, fn, valueReferences[i], &b)) return fmi3Error;
        values[i] = b ? fmi3True : fmi3False;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Boolean values[], size_t nValues) {
    const char *fn = "fmi3SetBoolean";
    size_t i;
    INST();
    if (nValueReferences == 0) return fmi3OK;
    NEED(valueReferences, fn, "valueReferences");
    NEED(values, fn, "values");
    if (nValues != nValueReferences)
        return (fmi3Status)gm_fail(m, "%s: nValues = %lu must equal nValueReferences = %lu", fn,
                                   (unsigned long)nValues, (unsigned long)nValueReferences);
    for (i = 0; i < nValueReferences; i++)
        if (gm_set_bool(m, fn, valueReferences[i], values[i] ? 1 : 0)) return fmi3Error;
    return fmi3OK;
}

/* This FMU has no variables of these types: any value reference is wrong. */
#define NO_SUCH_TYPE(fname, ctype, constness)                                                                  \
    fmi3Status fname(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                     constness ctype values[], size_t nValues) {                                               \
        INST();                                                                                                \
        (void)values, (void)nValues;                                                                           \
        if (nValueReferences == 0) return fmi3OK;                                                              \
        NEED(valueReferences, #fname, "valueReferences");                                                      \
        return (fmi3Status)gm_fail(m, "%s: value reference %u: this FMU has no variable of this type", #fname, \
                                   (unsigned)valueReferences[0]);                                              \
    }
#define NOTHING
NO_SUCH_TYPE(fmi3GetFloat32, fmi3Float32, NOTHING)
NO_SUCH_TYPE(fmi3GetInt8, fmi3Int8, NOTHING)
NO_SUCH_TYPE(fmi3GetUInt8, fmi3UInt8, NOTHING)
NO_SUCH_TYPE(fmi3GetInt16, fmi3Int16, NOTHING)
NO_SUCH_TYPE(fmi3GetUInt16, fmi3UInt16, NOTHING)
NO_SUCH_TYPE(fmi3GetInt32, fmi3Int32, NOTHING)
NO_SUCH_TYPE(fmi3GetUInt32, fmi3UInt32, NOTHING)
NO_SUCH_TYPE(fmi3GetInt64, fmi3Int64, NOTHING)
NO_SUCH_TYPE(fmi3GetUInt64, fmi3UInt64, NOTHING)
NO_SUCH_TYPE(fmi3GetString, fmi3String, NOTHING)
NO_SUCH_TYPE(fmi3SetFloat32, fmi3Float32, const)
NO_SUCH_TYPE(fmi3SetInt8, fmi3Int8, const)
NO_SUCH_TYPE(fmi3SetUInt8, fmi3UInt8, const)
NO_SUCH_TYPE(fmi3SetInt16, fmi3Int16, const)
NO_SUCH_TYPE(fmi3SetUInt16, fmi3UInt16, const)
NO_SUCH_TYPE(fmi3SetInt32, fmi3Int32, const)
NO_SUCH_TYPE(fmi3SetUInt32, fmi3UInt32, const)
NO_SUCH_TYPE(fmi3SetInt64, fmi3Int64, const)
NO_SUCH_TYPE(fmi3SetUInt64, fmi3UInt64, const)
NO_SUCH_TYPE(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    INST();
    (void)valueSizes, (void)values, (void)nValues;
    if (nValueReferences == 0) return fmi3OK;
    NEED(valueReferences, "fmi3GetBinary", "valueReferences");
    return (fmi3Status)gm_fail(m, "fmi3GetBinary: value reference %u: this FMU has no Binary variable",
                               (unsigned)valueReferences[0]);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    INST();
    (void)valueSizes, (void)values, (void)nValues;
    if (nValueReferences == 0) return fmi3OK;
    NEED(valueReferences, "fmi3SetBinary", "valueReferences");
    return (fmi3Status)gm_fail(m, "fmi3SetBinary: value reference %u: this FMU has no Binary variable",
                               (unsigned)valueReferences[0]);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
    INST();
    (void)valueReferences, (void)nValueReferences, (void)values;
    return (fmi3Status)gm_fail(m, "fmi3GetClock: this FMU has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
    INST();
    (void)valueReferences, (void)nValueReferences, (void)values;
    return (fmi3Status)gm_fail(m, "fmi3SetClock: this FMU has no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    INST();
    (void)valueReference, (void)nDependencies;
    return (fmi3Status)gm_fail(m, "fmi3GetNumberOfVariableDependencies: not provided (see the model structure)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    INST();
    (void)dependent, (void)elementIndicesOfDependent, (void)independents, (void)elementIndicesOfIndependents;
    (void)dependencyKinds, (void)nDependencies;
    return (fmi3Status)gm_fail(m, "fmi3GetVariableDependencies: not provided (see the model structure)");
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    GmSnapshot *snap;
    INST();
    NEED(FMUState, "fmi3GetFMUState", "FMUState");
    snap = (GmSnapshot *)*FMUState;
    if (snap && snap->magic != GM_SNAPSHOT_MAGIC)
        return (fmi3Status)gm_fail(m, "fmi3GetFMUState: *FMUState is neither NULL nor one of this FMU's states");
    if (!snap) {
        snap = (GmSnapshot *)calloc(1, sizeof(GmSnapshot));
        if (!snap) return (fmi3Status)gm_fail(m, "fmi3GetFMUState: out of memory");
        if (gm_store(m, "fmi3GetFMUState", snap)) {
            free(snap);
            return fmi3Error;
        }
        *FMUState = snap;
        return fmi3OK;
    }
    return (fmi3Status)gm_store(m, "fmi3GetFMUState", snap);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    INST();
    NEED(FMUState, "fmi3SetFMUState", "FMUState");
    return (fmi3Status)gm_restore(m, "fmi3SetFMUState", (const GmSnapshot *)FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    GmSnapshot *snap;
    INST();
    if (!FMUState || !*FMUState) return fmi3OK;
    snap = (GmSnapshot *)*FMUState;
    if (snap->magic != GM_SNAPSHOT_MAGIC) return (fmi3Status)gm_fail(m, "fmi3FreeFMUState: not one of this FMU's states");
    snap->magic = 0;
    free(snap);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    INST();
    NEED(size, "fmi3SerializedFMUStateSize", "size");
    if (!FMUState || ((GmSnapshot *)FMUState)->magic != GM_SNAPSHOT_MAGIC)
        return (fmi3Status)gm_fail(m, "fmi3SerializedFMUStateSize: not one of this FMU's states");
    *size = gm_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    INST();
    return (fmi3Status)gm_serialize(m, "fmi3SerializeFMUState", (const GmSnapshot *)FMUState,
                                    (unsigned char *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    GmSnapshot *snap;
    INST();
    NEED(FMUState, "fmi3DeserializeFMUState", "FMUState");
    {
        /* like Get*FMUstate, a state of this FMU passed in is overwritten (fmpy passes one for re-use) */
        GmSnapshot tmp;
        if (gm_deserialize(m, "fmi3DeserializeFMUState", (const unsigned char *)serializedState, size, &tmp)) return fmi3Error;
        snap = (GmSnapshot *)*FMUState;
        if (!snap || snap->magic != GM_SNAPSHOT_MAGIC) {
            snap = (GmSnapshot *)calloc(1, sizeof(GmSnapshot));
            if (!snap) return (fmi3Status)gm_fail(m, "fmi3DeserializeFMUState: out of memory");
        }
        *snap = tmp;
        *FMUState = snap;
        return fmi3OK;
    }
}

#define NOT_PROVIDED(call, what)                                              \
    do {                                                                      \
        INST();                                                               \
        return (fmi3Status)gm_fail(m, "%s: not supported by this FMU (%s)", call, what); \
    } while (0)

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity;
    (void)nSensitivity;
    NOT_PROVIDED("fmi3GetDirectionalDerivative", "providesDirectionalDerivatives=false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity;
    (void)nSensitivity;
    NOT_PROVIDED("fmi3GetAdjointDerivative", "providesAdjointDerivatives=false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { NOT_PROVIDED("fmi3EnterConfigurationMode", "no structural parameters"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { NOT_PROVIDED("fmi3ExitConfigurationMode", "no structural parameters"); }

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences, (void)nValueReferences, (void)intervals, (void)qualifiers;
    NOT_PROVIDED("fmi3GetIntervalDecimal", "no clocks");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions, (void)qualifiers;
    NOT_PROVIDED("fmi3GetIntervalFraction", "no clocks");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    NOT_PROVIDED("fmi3GetShiftDecimal", "no clocks");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    NOT_PROVIDED("fmi3GetShiftFraction", "no clocks");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences, (void)nValueReferences, (void)intervals;
    NOT_PROVIDED("fmi3SetIntervalDecimal", "no clocks");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    NOT_PROVIDED("fmi3SetIntervalFraction", "no clocks");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    NOT_PROVIDED("fmi3SetShiftDecimal", "no clocks");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    NOT_PROVIDED("fmi3SetShiftFraction", "no clocks");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { NOT_PROVIDED("fmi3EvaluateDiscreteStates", "providesEvaluateDiscreteStates=false"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate, (void)terminateSimulation, (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged, (void)nextEventTimeDefined, (void)nextEventTime;
    NOT_PROVIDED("fmi3UpdateDiscreteStates", "no event mode");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { NOT_PROVIDED("fmi3EnterContinuousTimeMode", "Co-Simulation only"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    NOT_PROVIDED("fmi3CompletedIntegratorStep", "Co-Simulation only");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)time;
    NOT_PROVIDED("fmi3SetTime", "Co-Simulation only");
}
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[], size_t n) {
    (void)continuousStates, (void)n;
    NOT_PROVIDED("fmi3SetContinuousStates", "Co-Simulation only");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t n) {
    (void)derivatives, (void)n;
    NOT_PROVIDED("fmi3GetContinuousStateDerivatives", "Co-Simulation only");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t n) {
    (void)eventIndicators, (void)n;
    NOT_PROVIDED("fmi3GetEventIndicators", "Co-Simulation only");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t n) {
    (void)continuousStates, (void)n;
    NOT_PROVIDED("fmi3GetContinuousStates", "Co-Simulation only");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t n) {
    (void)nominals, (void)n;
    NOT_PROVIDED("fmi3GetNominalsOfContinuousStates", "Co-Simulation only");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    INST();
    NEED(nEventIndicators, "fmi3GetNumberOfEventIndicators", "nEventIndicators");
    *nEventIndicators = 0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    INST();
    NEED(nContinuousStates, "fmi3GetNumberOfContinuousStates", "nContinuousStates");
    *nContinuousStates = 0;
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    INST();
    return (fmi3Status)gm_fail(m, "fmi3EnterStepMode: illegal call sequence: without event mode, "
                                  "fmi3ExitInitializationMode already enters step mode");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)valueReferences, (void)nValueReferences, (void)orders, (void)values, (void)nValues;
    NOT_PROVIDED("fmi3GetOutputDerivatives", "maxOutputDerivativeOrder=0");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    GmStatus r;
    INST();
    (void)noSetFMUStatePriorToCurrentPoint;
    NEED(eventHandlingNeeded, "fmi3DoStep", "eventHandlingNeeded");
    NEED(terminateSimulation, "fmi3DoStep", "terminateSimulation");
    NEED(earlyReturn, "fmi3DoStep", "earlyReturn");
    NEED(lastSuccessfulTime, "fmi3DoStep", "lastSuccessfulTime");
    r = gm_do_step(m, "fmi3DoStep", currentCommunicationPoint, communicationStepSize);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = m->d.time;
    return (fmi3Status)r;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference, (void)activationTime;
    NOT_PROVIDED("fmi3ActivateModelPartition", "Co-Simulation only");
}
