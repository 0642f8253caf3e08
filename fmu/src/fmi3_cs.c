/* FMI 3.0 Co-Simulation interface of the JKRImpact model, from the same core as the 2.0 build.
 * With eventModeUsed and earlyReturnAllowed, doStep returns early at each contact and separation
 * (lastSuccessfulTime = the event time) and asks for event handling; with both off it behaves
 * exactly like the FMI 2.0 build. Plumbing only: physics in jkr_model.c, variables in
 * jkr_access.c, state machine and logging in fmu_instance.c. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_instance.h"
#include "jkr_access.h"

#include "jkr_guid.h" /* MODEL_GUID, generated with the model description */

typedef struct {
    Instance base; /* first: an fmi3Instance is also an Instance */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Fmu3;

#define SETTABLE (PHASE_BIT(PHASE_INSTANTIATED) | PHASE_BIT(PHASE_INITIALIZATION) | PHASE_BIT(PHASE_STEP) | PHASE_BIT(PHASE_EVENT))

static void forward_log(void *owner, int status, const char *category, const char *message) {
    Fmu3 *f = owner;
    if (f->log) f->log(f->env, (fmi3Status)status, category, message);
}

static fmi3Status status_of(int status) { return status == STATUS_OK ? fmi3OK : fmi3Error; }
static fmi3Status refuse(fmi3Instance instance, const char *function, const char *reason) {
    return status_of(instance_fail(instance, function, reason));
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n, const fmi3String categories[]) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3SetDebugLogging", PHASES_ANY)) return fmi3Error;
    return status_of(instance_set_categories(c, loggingOn, n, categories));
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resources, (void)visible, (void)required, (void)nRequired, (void)intermediateUpdate;
    Fmu3 probe = {.env = env, .log = logMessage};
    instance_init(&probe.base, name, &probe, forward_log, loggingOn);
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        instance_fail(&probe.base, "fmi3InstantiateCoSimulation", "instantiationToken does not match this FMU's model description");
        return NULL;
    }
    Fmu3 *f = calloc(1, sizeof(Fmu3));
    if (!f) return NULL;
    f->env = env, f->log = logMessage;
    instance_init(&f->base, name, f, forward_log, loggingOn);
    f->base.event_mode_used = eventModeUsed;
    f->base.early_return_allowed = earlyReturnAllowed;
    return f;
}

static fmi3Instance unsupported_interface(fmi3String name, fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
    Fmu3 probe = {.env = env, .log = logMessage};
    instance_init(&probe.base, name, &probe, forward_log, 1);
    instance_fail(&probe.base, "fmi3Instantiate", "this FMU supports co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                          fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
    (void)token, (void)resources, (void)visible, (void)loggingOn;
    return unsupported_interface(name, env, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lock,
                                               fmi3UnlockPreemptionCallback unlock) {
    (void)token, (void)resources, (void)visible, (void)loggingOn, (void)clockUpdate, (void)lock, (void)unlock;
    return unsupported_interface(name, env, logMessage);
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *c = instance;
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    if (!instance_allowed(c, "fmi3EnterInitializationMode", PHASE_BIT(PHASE_INSTANTIATED))) return fmi3Error;
    c->start_time = startTime;
    c->phase = PHASE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3ExitInitializationMode", PHASE_BIT(PHASE_INITIALIZATION))) return fmi3Error;
    if (instance_initialize(c) != STATUS_OK) return fmi3Error;
    if (c->event_mode_used) c->phase = PHASE_EVENT; /* FMI 3.0: Event Mode follows initialization */
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3EnterEventMode", PHASE_BIT(PHASE_STEP))) return fmi3Error;
    if (!c->event_mode_used) return refuse(instance, "fmi3EnterEventMode", "instantiated with eventModeUsed = false");
    c->phase = PHASE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *needUpdate, fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3UpdateDiscreteStates", PHASE_BIT(PHASE_EVENT))) return fmi3Error;
    /* contact and separation were handled inside doStep: nothing is left to update here */
    *needUpdate = *terminate = *nominalsChanged = *valuesChanged = *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3EnterStepMode", PHASE_BIT(PHASE_EVENT))) return fmi3Error;
    c->phase = PHASE_STEP;
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    Instance *c = instance;
    int event;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = *terminateSimulation = *earlyReturn = fmi3False;
    if (!instance_allowed(c, "fmi3DoStep", PHASE_BIT(PHASE_STEP))) return fmi3Error;
    int contacts = c->model.st.n_contacts, in_contact = c->model.st.in_contact;
    int status = instance_step(c, t, h, c->early_return_allowed, &event, lastSuccessfulTime);
    if (status != STATUS_OK) return fmi3Error;
    *earlyReturn = event && *lastSuccessfulTime < t + h;
    *eventHandlingNeeded = c->event_mode_used && (c->model.st.n_contacts != contacts || c->model.st.in_contact != in_contact);
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3Terminate", PHASE_BIT(PHASE_STEP) | PHASE_BIT(PHASE_EVENT) | PHASE_BIT(PHASE_FAILED))) return fmi3Error;
    c->phase = PHASE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3Reset", PHASES_ANY)) return fmi3Error;
    instance_reset(c);
    return fmi3OK;
}

/* --- variables -------------------------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3GetFloat64", PHASES_ANY)) return fmi3Error;
    if (nValues != nvr) return refuse(instance, "fmi3GetFloat64", "nValues must equal nValueReferences (scalars only)");
    for (size_t i = 0; i < nvr; i++)
        if (jkr_get_real(&c->model, vr[i], &values[i]) != ACCESS_OK) return refuse(instance, "fmi3GetFloat64", "unknown value reference");
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3GetInt32", PHASES_ANY)) return fmi3Error;
    if (nValues != nvr) return refuse(instance, "fmi3GetInt32", "nValues must equal nValueReferences (scalars only)");
    for (size_t i = 0; i < nvr; i++)
        if (jkr_get_integer(&c->model, vr[i], &values[i]) != ACCESS_OK) return refuse(instance, "fmi3GetInt32", "unknown value reference");
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[], size_t nValues) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3GetBoolean", PHASES_ANY)) return fmi3Error;
    if (nValues != nvr) return refuse(instance, "fmi3GetBoolean", "nValues must equal nValueReferences (scalars only)");
    for (size_t i = 0; i < nvr; i++) {
        int v;
        if (jkr_get_boolean(&c->model, vr[i], &v) != ACCESS_OK) return refuse(instance, "fmi3GetBoolean", "unknown value reference");
        values[i] = v != 0;
    }
    return fmi3OK;
}

static fmi3Status finish_set(Instance *c, const char *function, int rc, const char *msg) {
    if (rc == ACCESS_UNKNOWN) return refuse(c, function, "unknown or read-only value reference");
    return rc == ACCESS_OK ? fmi3OK : refuse(c, function, msg);
}

#define SETTER(NAME, TYPE, ACCESS)                                                                                \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const TYPE values[], size_t nValues) { \
        Instance *c = instance;                                                                                   \
        char msg[256] = "";                                                                                       \
        if (!instance_allowed(c, #NAME, SETTABLE)) return fmi3Error;                                              \
        if (nValues != nvr) return refuse(instance, #NAME, "nValues must equal nValueReferences (scalars only)"); \
        int settable = c->phase == PHASE_INSTANTIATED || c->phase == PHASE_INITIALIZATION;                        \
        for (size_t i = 0; i < nvr; i++) {                                                                        \
            fmi3Status s = finish_set(c, #NAME, ACCESS(&c->model, vr[i], values[i], settable, msg, sizeof msg), msg); \
            if (s != fmi3OK) return s;                                                                            \
        }                                                                                                         \
        return fmi3OK;                                                                                            \
    }

SETTER(fmi3SetFloat64, fmi3Float64, jkr_set_real)
SETTER(fmi3SetInt32, fmi3Int32, jkr_set_integer)
SETTER(fmi3SetBoolean, fmi3Boolean, jkr_set_boolean)

/* Types this FMU has no variables of: any non-empty access is an error. */
#define NO_VARIABLES_GET(NAME, TYPE)                                                                               \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, TYPE values[], size_t nValues) { \
        (void)vr, (void)values, (void)nValues;                                                                     \
        return nvr == 0 ? fmi3OK : refuse(instance, #NAME, "this FMU has no variables of this type");              \
    }
#define NO_VARIABLES_SET(NAME, TYPE)                                                                                     \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const TYPE values[], size_t nValues) { \
        (void)vr, (void)values, (void)nValues;                                                                           \
        return nvr == 0 ? fmi3OK : refuse(instance, #NAME, "this FMU has no variables of this type");                    \
    }
#define NO_VARIABLES(TYPE) NO_VARIABLES_GET(fmi3Get##TYPE, fmi3##TYPE) NO_VARIABLES_SET(fmi3Set##TYPE, fmi3##TYPE)

NO_VARIABLES(Float32)
NO_VARIABLES(Int8)
NO_VARIABLES(UInt8)
NO_VARIABLES(Int16)
NO_VARIABLES(UInt16)
NO_VARIABLES(UInt32)
NO_VARIABLES(Int64)
NO_VARIABLES(UInt64)
NO_VARIABLES(String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t sizes[], fmi3Binary values[], size_t nValues) {
    (void)vr, (void)sizes, (void)values, (void)nValues;
    return nvr == 0 ? fmi3OK : refuse(instance, "fmi3GetBinary", "this FMU has no binary variables");
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[], const fmi3Binary values[],
                         size_t nValues) {
    (void)vr, (void)sizes, (void)values, (void)nValues;
    return nvr == 0 ? fmi3OK : refuse(instance, "fmi3SetBinary", "this FMU has no binary variables");
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr, (void)values;
    return nvr == 0 ? fmi3OK : refuse(instance, "fmi3GetClock", "this FMU has no clocks");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr, (void)values;
    return nvr == 0 ? fmi3OK : refuse(instance, "fmi3SetClock", "this FMU has no clocks");
}

/* --- FMU state -------------------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3GetFMUState", PHASES_ANY)) return fmi3Error;
    Instance *copy = *state ? *state : malloc(sizeof(Instance));
    if (!copy) return refuse(instance, "fmi3GetFMUState", "out of memory");
    *copy = *c;
    *state = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) {
    Instance *c = instance;
    if (!instance_allowed(c, "fmi3SetFMUState", PHASES_ANY)) return fmi3Error;
    if (!state) return refuse(instance, "fmi3SetFMUState", "no state given");
    instance_restore(c, state);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) {
    (void)instance;
    if (state && *state) free(*state), *state = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size) {
    (void)instance, (void)state;
    *size = instance_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte bytes[], size_t size) {
    if (!state || size < instance_state_size()) return refuse(instance, "fmi3SerializeFMUState", "no state, or buffer too small");
    instance_serialize(state, bytes);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size, fmi3FMUState *state) {
    Instance *c = instance;
    Instance *copy = *state ? *state : malloc(sizeof(Instance));
    if (!copy) return refuse(instance, "fmi3DeserializeFMUState", "out of memory");
    *copy = *c;
    if (instance_deserialize(copy, bytes, size) != STATUS_OK) {
        if (!*state) free(copy);
        return refuse(instance, "fmi3DeserializeFMUState", "not a JKRImpact state of this build");
    }
    *state = copy;
    return fmi3OK;
}

/* --- not provided by this co-simulation FMU ----------------------------------------------------- */

/* Stubs keep the standard's parameter names for readability; they use none of them. */
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif

#define NOT_PROVIDED(NAME, ...)                              \
    fmi3Status NAME(fmi3Instance instance, __VA_ARGS__) {   \
        return refuse(instance, #NAME, "not provided by this FMU"); \
    }

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr, size_t *n) {
    (void)vr, (void)n;
    return refuse(instance, "fmi3GetNumberOfVariableDependencies", "not provided by this FMU");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    (void)dependent, (void)elementIndicesOfDependent, (void)independents, (void)elementIndicesOfIndependents, (void)dependencyKinds, (void)nDependencies;
    return refuse(instance, "fmi3GetVariableDependencies", "not provided by this FMU");
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity, (void)nSensitivity;
    return refuse(instance, "fmi3GetDirectionalDerivative", "not provided by this FMU");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity, (void)nSensitivity;
    return refuse(instance, "fmi3GetAdjointDerivative", "not provided by this FMU");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { return refuse(instance, "fmi3EnterConfigurationMode", "no structural parameters"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { return refuse(instance, "fmi3ExitConfigurationMode", "no structural parameters"); }
NOT_PROVIDED(fmi3GetIntervalDecimal, const fmi3ValueReference vr[], size_t n, fmi3Float64 intervals[], fmi3IntervalQualifier q[])
NOT_PROVIDED(fmi3GetIntervalFraction, const fmi3ValueReference vr[], size_t n, fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier q[])
NOT_PROVIDED(fmi3GetShiftDecimal, const fmi3ValueReference vr[], size_t n, fmi3Float64 shifts[])
NOT_PROVIDED(fmi3GetShiftFraction, const fmi3ValueReference vr[], size_t n, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3SetIntervalDecimal, const fmi3ValueReference vr[], size_t n, const fmi3Float64 intervals[])
NOT_PROVIDED(fmi3SetIntervalFraction, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3SetShiftDecimal, const fmi3ValueReference vr[], size_t n, const fmi3Float64 shifts[])
NOT_PROVIDED(fmi3SetShiftFraction, const fmi3ValueReference vr[], size_t n, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { return refuse(instance, "fmi3EvaluateDiscreteStates", "not provided by this FMU"); }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { return refuse(instance, "fmi3EnterContinuousTimeMode", "co-simulation only"); }
NOT_PROVIDED(fmi3CompletedIntegratorStep, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
NOT_PROVIDED(fmi3SetTime, fmi3Float64 time)
NOT_PROVIDED(fmi3SetContinuousStates, const fmi3Float64 x[], size_t n)
NOT_PROVIDED(fmi3GetContinuousStateDerivatives, fmi3Float64 derivatives[], size_t n)
NOT_PROVIDED(fmi3GetEventIndicators, fmi3Float64 indicators[], size_t n)
NOT_PROVIDED(fmi3GetContinuousStates, fmi3Float64 x[], size_t n)
NOT_PROVIDED(fmi3GetNominalsOfContinuousStates, fmi3Float64 nominals[], size_t n)
NOT_PROVIDED(fmi3GetNumberOfEventIndicators, size_t *n)
NOT_PROVIDED(fmi3GetNumberOfContinuousStates, size_t *n)
NOT_PROVIDED(fmi3GetOutputDerivatives, const fmi3ValueReference vr[], size_t n, const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
NOT_PROVIDED(fmi3ActivateModelPartition, fmi3ValueReference clock, fmi3Float64 activationTime)

#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
