/* What the FMI 2.0 and 3.0 wrappers share: an instance (the model plus its FMI state machine),
 * logging, state checks, and the serialised FMU state. No FMI types here. */
#ifndef FMU_INSTANCE_H
#define FMU_INSTANCE_H

#include <stddef.h>

#include "jkr_model.h"

typedef enum { PHASE_INSTANTIATED, PHASE_INITIALIZATION, PHASE_STEP, PHASE_EVENT, PHASE_TERMINATED, PHASE_FAILED } Phase;
enum { STATUS_OK = 0, STATUS_WARNING = 1, STATUS_ERROR = 3 }; /* the values of fmi2Status and fmi3Status */
enum { LOG_EVENTS = 1, LOG_ERROR = 2, LOG_ALL = 4 };

#define PHASES_ANY 0x3Fu
#define PHASE_BIT(p) (1u << (p))

typedef void (*LogMessage)(void *owner, int status, const char *category, const char *message);

typedef struct {
    JKRModel model;
    Phase phase;
    double start_time;
    int logging_on, categories;
    int event_mode_used, early_return_allowed; /* FMI 3.0 only */
    char name[128];
    void *owner; /* the wrapper object, handed to log */
    LogMessage log;
} Instance;

void instance_init(Instance *c, const char *name, void *owner, LogMessage log, int logging_on);
void instance_reset(Instance *c);
void instance_log(Instance *c, int status, int category, const char *fmt, ...);
int instance_fail(Instance *c, const char *function, const char *reason); /* logs, returns STATUS_ERROR */
int instance_allowed(Instance *c, const char *function, unsigned phases);
int instance_set_categories(Instance *c, int logging_on, size_t n, const char *const categories[]);
int instance_initialize(Instance *c);
/* Step from t by h (t must be the instance's time). With stop_at_events the step ends at the first
 * contact or separation; *t_reached tells where. Returns STATUS_OK or STATUS_ERROR. */
int instance_step(Instance *c, double t, double h, int stop_at_events, int *event, double *t_reached);

/* Serialised state: a tag, the model and the FMI phase; the wrappers own the memory. */
size_t instance_state_size(void);
void instance_serialize(const Instance *c, unsigned char *bytes);
int instance_deserialize(Instance *into, const unsigned char *bytes, size_t size);
void instance_restore(Instance *c, const Instance *saved);

#endif
