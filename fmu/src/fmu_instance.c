#include "fmu_instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static const char *const CATEGORIES[] = {"logEvents", "logStatusError", "logAll"};
static const unsigned char TAG[8] = {'J', 'K', 'R', 'S', 'T', 'A', 'T', '1'};

void instance_init(Instance *c, const char *name, void *owner, LogMessage log, int logging_on) {
    memset(c, 0, sizeof *c);
    snprintf(c->name, sizeof c->name, "%s", name ? name : "JKRImpact");
    c->owner = owner;
    c->log = log;
    c->logging_on = logging_on;
    c->categories = LOG_EVENTS | LOG_ERROR | LOG_ALL;
    instance_reset(c);
}

void instance_reset(Instance *c) {
    memset(&c->model, 0, sizeof c->model);
    jkr_default_parameters(&c->model.p);
    c->phase = PHASE_INSTANTIATED;
    c->start_time = 0.0;
}

void instance_log(Instance *c, int status, int category, const char *fmt, ...) {
    if (!c->log) return;
    if (status < STATUS_ERROR && !(c->logging_on && (c->categories & (category | LOG_ALL)))) return;
    char text[512];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    const char *name = category == LOG_EVENTS ? CATEGORIES[0] : status >= STATUS_ERROR ? CATEGORIES[1] : CATEGORIES[2];
    c->log(c->owner, status, name, text);
}

int instance_fail(Instance *c, const char *function, const char *reason) {
    instance_log(c, STATUS_ERROR, LOG_ERROR, "%s: %s", function, reason);
    return STATUS_ERROR;
}

int instance_allowed(Instance *c, const char *function, unsigned phases) {
    if (!c) return 0;
    if (phases & PHASE_BIT(c->phase)) return 1;
    instance_fail(c, function, "not allowed in the current state of the FMU");
    return 0;
}

int instance_set_categories(Instance *c, int logging_on, size_t n, const char *const categories[]) {
    int chosen = n == 0 ? (LOG_EVENTS | LOG_ERROR | LOG_ALL) : 0;
    for (size_t i = 0; i < n; i++) {
        int found = 0;
        for (int k = 0; k < 3; k++)
            if (categories[i] && strcmp(categories[i], CATEGORIES[k]) == 0) chosen |= 1 << k, found = 1;
        if (!found) return instance_fail(c, "SetDebugLogging", "unknown log category");
    }
    c->logging_on = logging_on, c->categories = chosen;
    return STATUS_OK;
}

int instance_initialize(Instance *c) {
    char msg[256];
    if (jkr_initialize(&c->model, c->start_time, msg, sizeof msg) != JKR_OK) {
        c->phase = PHASE_FAILED;
        return instance_fail(c, "ExitInitializationMode", msg);
    }
    c->phase = PHASE_STEP;
    return STATUS_OK;
}

int instance_step(Instance *c, double t, double h, int stop_at_events, int *event, double *t_reached) {
    char msg[256];
    JKRState *st = &c->model.st;
    if (!(h >= 0.0) || !isfinite(h)) return instance_fail(c, "DoStep", "the communication step size must be finite and >= 0");
    if (fabs(t - st->t) > 1e-9 * (fabs(st->t) + h) + 1e-300)
        return instance_fail(c, "DoStep", "currentCommunicationPoint does not match the FMU's time");
    int rc = jkr_advance(&c->model, t + h, stop_at_events, msg, sizeof msg);
    if (rc == JKR_ERROR) {
        c->phase = PHASE_FAILED;
        return instance_fail(c, "DoStep", msg);
    }
    *event = rc == JKR_EVENT;
    *t_reached = st->t;
    if (*event)
        instance_log(c, STATUS_OK, LOG_EVENTS, "t = %.17g s: %s (contacts so far: %d, e_n of the last separation: %g)", st->t,
                     st->in_contact ? "contact formed" : "separation", st->n_contacts, st->e_n);
    return STATUS_OK;
}

size_t instance_state_size(void) { return sizeof TAG + sizeof(JKRModel) + sizeof(int) + sizeof(double); }

void instance_serialize(const Instance *c, unsigned char *bytes) {
    int phase = (int)c->phase;
    memcpy(bytes, TAG, sizeof TAG);
    memcpy(bytes + sizeof TAG, &c->model, sizeof(JKRModel));
    memcpy(bytes + sizeof TAG + sizeof(JKRModel), &phase, sizeof phase);
    memcpy(bytes + sizeof TAG + sizeof(JKRModel) + sizeof phase, &c->start_time, sizeof(double));
}

int instance_deserialize(Instance *into, const unsigned char *bytes, size_t size) {
    int phase;
    if (size != instance_state_size() || memcmp(bytes, TAG, sizeof TAG) != 0) return STATUS_ERROR;
    memcpy(&into->model, bytes + sizeof TAG, sizeof(JKRModel));
    memcpy(&phase, bytes + sizeof TAG + sizeof(JKRModel), sizeof phase);
    memcpy(&into->start_time, bytes + sizeof TAG + sizeof(JKRModel) + sizeof phase, sizeof(double));
    if (phase < PHASE_INSTANTIATED || phase > PHASE_FAILED) return STATUS_ERROR;
    into->phase = (Phase)phase;
    return STATUS_OK;
}

void instance_restore(Instance *c, const Instance *saved) {
    c->model = saved->model;
    c->phase = saved->phase;
    c->start_time = saved->start_time;
}
