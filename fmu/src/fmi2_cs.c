/* FMI 2.0 Co-Simulation interface of the JKRImpact model: plumbing only. The physics is in
 * jkr_model.c, the variables in jkr_access.c, the state machine and logging in fmu_instance.c.
 * No globals: every call works on its own instance. */
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_instance.h"
#include "jkr_access.h"

#include "jkr_guid.h" /* MODEL_GUID, generated with the model description */

typedef struct {
    Instance base; /* first: an fmi2Component is also an Instance */
    fmi2CallbackFunctions cb;
} Fmu2;

#define SETTABLE (PHASE_BIT(PHASE_INSTANTIATED) | PHASE_BIT(PHASE_INITIALIZATION) | PHASE_BIT(PHASE_STEP))

static void forward_log(void *owner, int status, const char *category, const char *message) {
    Fmu2 *f = owner;
    if (f->cb.logger) f->cb.logger(f->cb.componentEnvironment, f->base.name, (fmi2Status)status, category, "%s", message);
}

static fmi2Status status_of(int status) { return status == STATUS_OK ? fmi2OK : fmi2Error; }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2SetDebugLogging", PHASES_ANY)) return fmi2Error;
    return status_of(instance_set_categories(c, loggingOn, n, categories));
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)resources, (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    Fmu2 probe;
    probe.cb = *functions;
    instance_init(&probe.base, name, &probe, forward_log, loggingOn);
    if (type != fmi2CoSimulation) { instance_fail(&probe.base, "fmi2Instantiate", "this FMU supports co-simulation only"); return NULL; }
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        instance_fail(&probe.base, "fmi2Instantiate", "GUID does not match this FMU's model description");
        return NULL;
    }
    Fmu2 *f = functions->allocateMemory(1, sizeof(Fmu2));
    if (!f) return NULL;
    f->cb = *functions;
    instance_init(&f->base, name, f, forward_log, loggingOn);
    return f;
}

void fmi2FreeInstance(fmi2Component comp) {
    Fmu2 *f = comp;
    if (f) f->cb.freeMemory(f);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = comp;
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    if (!instance_allowed(c, "fmi2SetupExperiment", PHASE_BIT(PHASE_INSTANTIATED))) return fmi2Error;
    c->start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2EnterInitializationMode", PHASE_BIT(PHASE_INSTANTIATED))) return fmi2Error;
    c->phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2ExitInitializationMode", PHASE_BIT(PHASE_INITIALIZATION))) return fmi2Error;
    return status_of(instance_initialize(c));
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2Terminate", PHASE_BIT(PHASE_STEP) | PHASE_BIT(PHASE_FAILED))) return fmi2Error;
    c->phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2Reset", PHASES_ANY)) return fmi2Error;
    instance_reset(c);
    return fmi2OK;
}

/* --- variables -------------------------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2GetReal", PHASES_ANY)) return fmi2Error;
    for (size_t i = 0; i < n; i++)
        if (jkr_get_real(&c->model, vr[i], &value[i]) != ACCESS_OK) return status_of(instance_fail(c, "fmi2GetReal", "unknown value reference"));
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2GetInteger", PHASES_ANY)) return fmi2Error;
    for (size_t i = 0; i < n; i++)
        if (jkr_get_integer(&c->model, vr[i], &value[i]) != ACCESS_OK) return status_of(instance_fail(c, "fmi2GetInteger", "unknown value reference"));
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2GetBoolean", PHASES_ANY)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        int v;
        if (jkr_get_boolean(&c->model, vr[i], &v) != ACCESS_OK) return status_of(instance_fail(c, "fmi2GetBoolean", "unknown value reference"));
        value[i] = v;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    (void)vr, (void)value;
    return n == 0 ? fmi2OK : status_of(instance_fail(comp, "fmi2GetString", "this FMU has no string variables"));
}

/* One setter for every type: the access call for element i, and how a refusal is reported. */
static fmi2Status finish_set(Instance *c, const char *function, int rc, const char *msg) {
    if (rc == ACCESS_UNKNOWN) return status_of(instance_fail(c, function, "unknown or read-only value reference"));
    return rc == ACCESS_OK ? fmi2OK : status_of(instance_fail(c, function, msg));
}

#define SETTER(NAME, TYPE, ACCESS)                                                                     \
    fmi2Status NAME(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const TYPE value[]) { \
        Instance *c = comp;                                                                            \
        char msg[256] = "";                                                                            \
        if (!instance_allowed(c, #NAME, SETTABLE)) return fmi2Error;                                   \
        int settable = c->phase != PHASE_STEP;                                                         \
        for (size_t i = 0; i < n; i++) {                                                               \
            fmi2Status s = finish_set(c, #NAME, ACCESS(&c->model, vr[i], value[i], settable, msg, sizeof msg), msg); \
            if (s != fmi2OK) return s;                                                                 \
        }                                                                                              \
        return fmi2OK;                                                                                 \
    }

SETTER(fmi2SetReal, fmi2Real, jkr_set_real)
SETTER(fmi2SetInteger, fmi2Integer, jkr_set_integer)
SETTER(fmi2SetBoolean, fmi2Boolean, jkr_set_boolean)

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    (void)vr, (void)value;
    return n == 0 ? fmi2OK : status_of(instance_fail(comp, "fmi2SetString", "this FMU has no string variables"));
}

/* --- FMU state: the model is plain data, so a state is a copy of the instance ------------------ */

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Fmu2 *f = comp;
    if (!instance_allowed(&f->base, "fmi2GetFMUstate", PHASES_ANY)) return fmi2Error;
    Instance *copy = *state ? *state : f->cb.allocateMemory(1, sizeof(Instance));
    if (!copy) return status_of(instance_fail(&f->base, "fmi2GetFMUstate", "out of memory"));
    *copy = f->base;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2SetFMUstate", PHASES_ANY)) return fmi2Error;
    if (!state) return status_of(instance_fail(c, "fmi2SetFMUstate", "no state given"));
    instance_restore(c, state);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Fmu2 *f = comp;
    if (!instance_allowed(&f->base, "fmi2FreeFMUstate", PHASES_ANY)) return fmi2Error;
    if (state && *state) f->cb.freeMemory(*state), *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    (void)state;
    if (!instance_allowed(comp, "fmi2SerializedFMUstateSize", PHASES_ANY)) return fmi2Error;
    *size = instance_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2SerializeFMUstate", PHASES_ANY)) return fmi2Error;
    if (!state || size < instance_state_size()) return status_of(instance_fail(c, "fmi2SerializeFMUstate", "no state, or buffer too small"));
    instance_serialize(state, (unsigned char *)bytes);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    Fmu2 *f = comp;
    if (!instance_allowed(&f->base, "fmi2DeSerializeFMUstate", PHASES_ANY)) return fmi2Error;
    Instance *copy = *state ? *state : f->cb.allocateMemory(1, sizeof(Instance));
    if (!copy) return status_of(instance_fail(&f->base, "fmi2DeSerializeFMUstate", "out of memory"));
    *copy = f->base;
    if (instance_deserialize(copy, (const unsigned char *)bytes, size) != STATUS_OK) {
        if (!*state) f->cb.freeMemory(copy);
        return status_of(instance_fail(&f->base, "fmi2DeSerializeFMUstate", "not a JKRImpact state of this build"));
    }
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[],
                                        size_t nz, const fmi2Real du[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)du, (void)dz;
    return status_of(instance_fail(comp, "fmi2GetDirectionalDerivative", "not provided by this FMU"));
}

/* --- co-simulation ---------------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    return status_of(instance_fail(comp, "fmi2SetRealInputDerivatives", "inputs are held over a step (canInterpolateInputs = false)"));
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    return status_of(instance_fail(comp, "fmi2GetRealOutputDerivatives", "not provided (maxOutputDerivativeOrder = 0)"));
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = comp;
    int event;
    double reached;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!instance_allowed(c, "fmi2DoStep", PHASE_BIT(PHASE_STEP))) return fmi2Error;
    return status_of(instance_step(c, t, h, 0, &event, &reached));
}

fmi2Status fmi2CancelStep(fmi2Component comp) { return status_of(instance_fail(comp, "fmi2CancelStep", "steps are synchronous")); }

static fmi2Status no_status(fmi2Component comp, const char *function) {
    return status_of(instance_fail(comp, function, "steps are synchronous: no pending status"));
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { (void)s, (void)v; return no_status(c, "fmi2GetStatus"); }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { (void)s, (void)v; return no_status(c, "fmi2GetIntegerStatus"); }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { (void)s, (void)v; return no_status(c, "fmi2GetBooleanStatus"); }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { (void)s, (void)v; return no_status(c, "fmi2GetStringStatus"); }

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Instance *c = comp;
    if (!instance_allowed(c, "fmi2GetRealStatus", PHASES_ANY)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return no_status(comp, "fmi2GetRealStatus");
    *value = c->model.st.t;
    return fmi2OK;
}
