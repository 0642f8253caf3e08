/* FMI 2.0 Co-Simulation interface of the JKRImpact model: plumbing only, the physics is in
 * jkr_model.c and the variables in jkr_access.c. No globals: every call works on its instance. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "jkr_access.h"
#include "jkr_model.h"

#ifndef MODEL_GUID
#error "MODEL_GUID must be defined by the build"
#endif

typedef enum { INSTANTIATED, INITIALIZATION, STEP_COMPLETE, TERMINATED, FAILED } Phase;
enum { LOG_EVENTS = 1, LOG_ERROR = 2, LOG_ALL = 4 };

typedef struct {
    JKRModel model;
    Phase phase;
    double start_time;
    fmi2CallbackFunctions cb;
    char name[128];
    int logging_on, categories;
} Instance;

static const char *CATEGORIES[] = {"logEvents", "logStatusError", "logAll"};

static void logf_(Instance *c, fmi2Status status, int category, const char *fmt, ...) {
    if (!c->cb.logger || !(c->logging_on || status >= fmi2Error)) return;
    if (status < fmi2Error && !(c->categories & (category | LOG_ALL))) return;
    char text[512];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    const char *name = category == LOG_EVENTS ? CATEGORIES[0] : status >= fmi2Error ? CATEGORIES[1] : CATEGORIES[2];
    c->cb.logger(c->cb.componentEnvironment, c->name, status, name, "%s", text);
}

static fmi2Status fail(Instance *c, const char *function, const char *reason) {
    logf_(c, fmi2Error, LOG_ERROR, "%s: %s", function, reason);
    return fmi2Error;
}

/* The phases in which a function may be called; anything else is an error. */
static int allowed(Instance *c, const char *function, unsigned phases) {
    if (!c) return 0;
    if (phases & (1u << c->phase)) return 1;
    fail(c, function, "not allowed in the current state of the FMU");
    return 0;
}
#define ANY ((1u << INSTANTIATED) | (1u << INITIALIZATION) | (1u << STEP_COMPLETE) | (1u << TERMINATED) | (1u << FAILED))
#define SETTABLE ((1u << INSTANTIATED) | (1u << INITIALIZATION) | (1u << STEP_COMPLETE))
#define RUNNING ((1u << INITIALIZATION) | (1u << STEP_COMPLETE) | (1u << TERMINATED) | (1u << FAILED))

static void reset_model(Instance *c) {
    memset(&c->model, 0, sizeof c->model);
    jkr_default_parameters(&c->model.p);
    c->phase = INSTANTIATED;
    c->start_time = 0.0;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    Instance *c = comp;
    if (!allowed(c, "fmi2SetDebugLogging", ANY)) return fmi2Error;
    c->logging_on = loggingOn;
    c->categories = n == 0 ? (LOG_EVENTS | LOG_ERROR | LOG_ALL) : 0;
    for (size_t i = 0; i < n; i++) {
        int found = 0;
        for (int k = 0; k < 3; k++)
            if (categories[i] && strcmp(categories[i], CATEGORIES[k]) == 0) c->categories |= 1 << k, found = 1;
        if (!found) return fail(c, "fmi2SetDebugLogging", "unknown log category");
    }
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)resources, (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    Instance tmp = {0};
    tmp.cb = *functions;
    snprintf(tmp.name, sizeof tmp.name, "%s", name ? name : "JKRImpact");
    if (type != fmi2CoSimulation) { fail(&tmp, "fmi2Instantiate", "this FMU supports co-simulation only"); return NULL; }
    if (!guid || strcmp(guid, MODEL_GUID) != 0) { fail(&tmp, "fmi2Instantiate", "GUID does not match this FMU's model description"); return NULL; }
    Instance *c = functions->allocateMemory(1, sizeof(Instance));
    if (!c) return NULL;
    *c = tmp;
    c->logging_on = loggingOn;
    c->categories = LOG_EVENTS | LOG_ERROR | LOG_ALL;
    reset_model(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = comp;
    if (c) c->cb.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = comp;
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    if (!allowed(c, "fmi2SetupExperiment", 1u << INSTANTIATED)) return fmi2Error;
    c->start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    if (!allowed(c, "fmi2EnterInitializationMode", 1u << INSTANTIATED)) return fmi2Error;
    c->phase = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    char msg[256];
    if (!allowed(c, "fmi2ExitInitializationMode", 1u << INITIALIZATION)) return fmi2Error;
    if (jkr_initialize(&c->model, c->start_time, msg, sizeof msg) != JKR_OK) {
        c->phase = FAILED;
        return fail(c, "fmi2ExitInitializationMode", msg);
    }
    c->phase = STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance *c = comp;
    if (!allowed(c, "fmi2Terminate", (1u << STEP_COMPLETE) | (1u << FAILED))) return fmi2Error;
    c->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = comp;
    if (!allowed(c, "fmi2Reset", ANY)) return fmi2Error;
    reset_model(c);
    return fmi2OK;
}

/* --- variables -------------------------------------------------------------------------------- */

#define GETTER(NAME, TYPE, CALL)                                                                         \
    fmi2Status NAME(fmi2Component comp, const fmi2ValueReference vr[], size_t n, TYPE value[]) {         \
        Instance *c = comp;                                                                              \
        if (!allowed(c, #NAME, ANY)) return fmi2Error;                                                   \
        for (size_t i = 0; i < n; i++) {                                                                 \
            int v = 0;                                                                                   \
            (void)v;                                                                                     \
            if (CALL != ACCESS_OK) return fail(c, #NAME, "unknown value reference");                     \
        }                                                                                                \
        return fmi2OK;                                                                                   \
    }

GETTER(fmi2GetReal, fmi2Real, jkr_get_real(&c->model, vr[i], &value[i]))
GETTER(fmi2GetInteger, fmi2Integer, jkr_get_integer(&c->model, vr[i], &value[i]))
GETTER(fmi2GetBoolean, fmi2Boolean, (jkr_get_boolean(&c->model, vr[i], &v) == ACCESS_OK ? (value[i] = v, ACCESS_OK) : ACCESS_UNKNOWN))

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    (void)vr, (void)value;
    return n == 0 ? fmi2OK : fail(comp, "fmi2GetString", "this FMU has no string variables");
}

#define SETTER(NAME, TYPE, CALL)                                                                         \
    fmi2Status NAME(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const TYPE value[]) {   \
        Instance *c = comp;                                                                              \
        char msg[256];                                                                                   \
        if (!allowed(c, #NAME, SETTABLE)) return fmi2Error;                                              \
        int settable = c->phase != STEP_COMPLETE;                                                        \
        for (size_t i = 0; i < n; i++) {                                                                 \
            int rc = CALL;                                                                               \
            if (rc == ACCESS_UNKNOWN) return fail(c, #NAME, "unknown or read-only value reference");    \
            if (rc != ACCESS_OK) return fail(c, #NAME, msg);                                             \
        }                                                                                                \
        return fmi2OK;                                                                                   \
    }

SETTER(fmi2SetReal, fmi2Real, jkr_set_real(&c->model, vr[i], value[i], settable, msg, sizeof msg))
SETTER(fmi2SetInteger, fmi2Integer, jkr_set_integer(&c->model, vr[i], value[i], settable, msg, sizeof msg))
SETTER(fmi2SetBoolean, fmi2Boolean, jkr_set_boolean(&c->model, vr[i], value[i], settable, msg, sizeof msg))

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    (void)vr, (void)value;
    return n == 0 ? fmi2OK : fail(comp, "fmi2SetString", "this FMU has no string variables");
}

/* --- FMU state: the model is plain data, so a state is a copy of it ------------------------------- */

static const unsigned char MAGIC[8] = {'J', 'K', 'R', 'S', 'T', 'A', 'T', '1'};

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Instance *c = comp;
    if (!allowed(c, "fmi2GetFMUstate", RUNNING | (1u << INSTANTIATED))) return fmi2Error;
    Instance *copy = *state ? *state : c->cb.allocateMemory(1, sizeof(Instance));
    if (!copy) return fail(c, "fmi2GetFMUstate", "out of memory");
    *copy = *c;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    Instance *c = comp;
    const Instance *saved = state;
    if (!allowed(c, "fmi2SetFMUstate", ANY)) return fmi2Error;
    if (!saved) return fail(c, "fmi2SetFMUstate", "no state given");
    c->model = saved->model;
    c->phase = saved->phase;
    c->start_time = saved->start_time;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Instance *c = comp;
    if (!allowed(c, "fmi2FreeFMUstate", ANY)) return fmi2Error;
    if (state && *state) c->cb.freeMemory(*state), *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    (void)state;
    if (!allowed(comp, "fmi2SerializedFMUstateSize", ANY)) return fmi2Error;
    *size = sizeof MAGIC + sizeof(JKRModel) + sizeof(int) + sizeof(double);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    Instance *c = comp;
    const Instance *saved = state;
    size_t need;
    if (fmi2SerializedFMUstateSize(comp, state, &need) != fmi2OK || !saved) return fmi2Error;
    if (size < need) return fail(c, "fmi2SerializeFMUstate", "buffer too small");
    int phase = (int)saved->phase;
    memcpy(bytes, MAGIC, sizeof MAGIC);
    memcpy(bytes + sizeof MAGIC, &saved->model, sizeof(JKRModel));
    memcpy(bytes + sizeof MAGIC + sizeof(JKRModel), &phase, sizeof phase);
    memcpy(bytes + sizeof MAGIC + sizeof(JKRModel) + sizeof phase, &saved->start_time, sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    Instance *c = comp;
    size_t need;
    if (fmi2SerializedFMUstateSize(comp, NULL, &need) != fmi2OK) return fmi2Error;
    if (size != need || memcmp(bytes, MAGIC, sizeof MAGIC) != 0) return fail(c, "fmi2DeSerializeFMUstate", "not a JKRImpact state of this build");
    Instance *copy = *state ? *state : c->cb.allocateMemory(1, sizeof(Instance));
    if (!copy) return fail(c, "fmi2DeSerializeFMUstate", "out of memory");
    int phase;
    *copy = *c;
    memcpy(&copy->model, bytes + sizeof MAGIC, sizeof(JKRModel));
    memcpy(&phase, bytes + sizeof MAGIC + sizeof(JKRModel), sizeof phase);
    memcpy(&copy->start_time, bytes + sizeof MAGIC + sizeof(JKRModel) + sizeof phase, sizeof(double));
    copy->phase = (Phase)phase;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[],
                                        size_t nz, const fmi2Real du[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)du, (void)dz;
    return fail(comp, "fmi2GetDirectionalDerivative", "not provided by this FMU");
}

/* --- co-simulation ---------------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    return fail(comp, "fmi2SetRealInputDerivatives", "inputs are held constant over a step (canInterpolateInputs = false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    return fail(comp, "fmi2GetRealOutputDerivatives", "not provided (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = comp;
    char msg[256];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(c, "fmi2DoStep", 1u << STEP_COMPLETE)) return fmi2Error;
    if (!(h >= 0.0)) return fail(c, "fmi2DoStep", "the communication step size must be >= 0");
    double now = c->model.st.t;
    if (fabs(t - now) > 1e-9 * (fabs(now) + h) + 1e-300) return fail(c, "fmi2DoStep", "currentCommunicationPoint does not match the FMU's time");
    int contacts = c->model.st.n_contacts, in_contact = c->model.st.in_contact;
    if (jkr_advance(&c->model, t + h, 0, msg, sizeof msg) != JKR_OK) {
        c->phase = FAILED;
        return fail(c, "fmi2DoStep", msg);
    }
    if (c->model.st.n_contacts != contacts || c->model.st.in_contact != in_contact)
        logf_(c, fmi2OK, LOG_EVENTS, "step to t = %g s: %d contact(s) formed so far, in contact: %d, e_n of the last separation: %g",
              t + h, c->model.st.n_contacts, c->model.st.in_contact, c->model.st.e_n);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) { return fail(comp, "fmi2CancelStep", "steps are synchronous"); }

static fmi2Status no_status(fmi2Component comp, const char *function) { return fail(comp, function, "steps are synchronous: no pending status"); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { (void)s, (void)v; return no_status(c, "fmi2GetStatus"); }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { (void)s, (void)v; return no_status(c, "fmi2GetIntegerStatus"); }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { (void)s, (void)v; return no_status(c, "fmi2GetBooleanStatus"); }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { (void)s, (void)v; return no_status(c, "fmi2GetStringStatus"); }

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Instance *c = comp;
    if (!allowed(c, "fmi2GetRealStatus", ANY)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return no_status(comp, "fmi2GetRealStatus");
    *value = c->model.st.t;
    return fmi2OK;
}
