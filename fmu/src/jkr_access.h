/* Get and set the model's variables by value reference (jkr_variables.h, generated from
 * fmu/variables.py). Shared by the FMI 2.0 and 3.0 wrappers. */
#ifndef JKR_ACCESS_H
#define JKR_ACCESS_H

#include <stddef.h>

#include "jkr_model.h"

enum { ACCESS_OK = 0, ACCESS_UNKNOWN = -1, ACCESS_REFUSED = -2 };

/* parameters_settable: the FMU is in a state where parameters may change (before initialization
 * ends). A refused value leaves the model unchanged and explains why in msg. */
int jkr_get_real(const JKRModel *m, unsigned vr, double *value);
int jkr_get_integer(const JKRModel *m, unsigned vr, int *value);
int jkr_get_boolean(const JKRModel *m, unsigned vr, int *value);
int jkr_set_real(JKRModel *m, unsigned vr, double value, int parameters_settable, char *msg, size_t n);
int jkr_set_integer(JKRModel *m, unsigned vr, int value, int parameters_settable, char *msg, size_t n);
int jkr_set_boolean(JKRModel *m, unsigned vr, int value, int parameters_settable, char *msg, size_t n);

#endif
