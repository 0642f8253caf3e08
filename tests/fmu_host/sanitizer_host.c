/* A C host for the JKRImpact FMU sources, compiled with them under -fsanitize=address,undefined
 * (tests/test_fmu_sanitizers.py): the FMI 2.0 and 3.0 lifecycles, every function with a NULL
 * instance, NULL pointer arguments, calls in the wrong state, non-finite times and step sizes, an
 * overflowing input, FMU states saved, restored, serialised and crafted byte by byte, the work
 * budget, a contact counter restored at INT_MAX, a start time of 1e8 s, an impact whose energy
 * budget fails at a loose tolerance, and many instances at once. Prints "clean" and exits 0 when every expectation holds. */
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"

static int failures, errors_logged;
static const char *guid;

#define EXPECT(cond)                                                                        \
    do {                                                                                    \
        if (!(cond)) failures++, fprintf(stderr, "line %d: failed: %s\n", __LINE__, #cond); \
    } while (0)

enum {
    VR_TIME = 0,
    VR_GAMMA = 9,
    VR_V0 = 10,
    VR_GAP0 = 11,
    VR_RTOL = 12,
    VR_F_EXT = 40,
    VR_E_N = 56,
    VR_N_CONTACTS = 60,
    VR_IN_CONTACT = 70
};
#ifndef JKR_REALS
#error "define JKR_REALS: the value references of every Real variable (from fmu/variables.py)"
#endif
static const unsigned REALS[] = {JKR_REALS};
#define N_REALS (sizeof REALS / sizeof REALS[0])

/* --- FMI 2.0 ---------------------------------------------------------------------------------- */

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String message, ...) {
    (void)env;
    EXPECT(name && category && message && message[0]);
    if (status == fmi2Error) errors_logged++;
}

static const fmi2CallbackFunctions CALLBACKS2 = {logger2, calloc, free, NULL, NULL};

static fmi2Component started2(void) {
    fmi2Component c =
        fmi2Instantiate("host2", fmi2CoSimulation, guid, "", &CALLBACKS2, fmi2False, fmi2False);
    EXPECT(c != NULL);
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c) == fmi2OK);
    EXPECT(fmi2ExitInitializationMode(c) == fmi2OK);
    return c;
}

static int finite_outputs2(fmi2Component c) {
    fmi2Real r[N_REALS];
    fmi2ValueReference n_vr = VR_N_CONTACTS;
    fmi2Integer n = -1;
    if (fmi2GetReal(c, REALS, N_REALS, r) != fmi2OK || fmi2GetInteger(c, &n_vr, 1, &n) != fmi2OK)
        return 0;
    for (size_t i = 0; i < N_REALS; i++)
        if (!isfinite(r[i])) return 0;
    return n >= 0;
}

static void null_instance2(void) {
    fmi2ValueReference vr = 50;
    fmi2Real x = 0;
    fmi2Integer k = 0;
    fmi2Boolean b = 0;
    fmi2String s = NULL;
    fmi2Status st;
    fmi2FMUstate state = NULL;
    size_t size = 0;
    fmi2Byte bytes[8];
    EXPECT(fmi2SetDebugLogging(NULL, fmi2True, 0, NULL) == fmi2Error);
    EXPECT(fmi2SetupExperiment(NULL, fmi2False, 0, 0, fmi2False, 0) == fmi2Error);
    EXPECT(fmi2EnterInitializationMode(NULL) == fmi2Error);
    EXPECT(fmi2ExitInitializationMode(NULL) == fmi2Error);
    EXPECT(fmi2Terminate(NULL) == fmi2Error);
    EXPECT(fmi2Reset(NULL) == fmi2Error);
    EXPECT(fmi2GetReal(NULL, &vr, 1, &x) == fmi2Error);
    EXPECT(fmi2GetInteger(NULL, &vr, 1, &k) == fmi2Error);
    EXPECT(fmi2GetBoolean(NULL, &vr, 1, &b) == fmi2Error);
    EXPECT(fmi2GetString(NULL, &vr, 1, &s) == fmi2Error);
    EXPECT(fmi2SetReal(NULL, &vr, 1, &x) == fmi2Error);
    EXPECT(fmi2SetInteger(NULL, &vr, 1, &k) == fmi2Error);
    EXPECT(fmi2SetBoolean(NULL, &vr, 1, &b) == fmi2Error);
    EXPECT(fmi2SetString(NULL, &vr, 1, &s) == fmi2Error);
    EXPECT(fmi2GetFMUstate(NULL, &state) == fmi2Error);
    EXPECT(fmi2SetFMUstate(NULL, state) == fmi2Error);
    EXPECT(fmi2FreeFMUstate(NULL, &state) == fmi2Error);
    EXPECT(fmi2SerializedFMUstateSize(NULL, state, &size) == fmi2Error);
    EXPECT(fmi2SerializeFMUstate(NULL, state, bytes, sizeof bytes) == fmi2Error);
    EXPECT(fmi2DeSerializeFMUstate(NULL, bytes, sizeof bytes, &state) == fmi2Error);
    EXPECT(fmi2GetDirectionalDerivative(NULL, &vr, 1, &vr, 1, &x, &x) == fmi2Error);
    EXPECT(fmi2SetRealInputDerivatives(NULL, &vr, 1, &k, &x) == fmi2Error);
    EXPECT(fmi2GetRealOutputDerivatives(NULL, &vr, 1, &k, &x) == fmi2Error);
    EXPECT(fmi2DoStep(NULL, 0.0, 1e-9, fmi2True) == fmi2Error);
    EXPECT(fmi2CancelStep(NULL) == fmi2Error);
    EXPECT(fmi2GetStatus(NULL, fmi2DoStepStatus, &st) == fmi2Error);
    EXPECT(fmi2GetRealStatus(NULL, fmi2LastSuccessfulTime, &x) == fmi2Error);
    EXPECT(fmi2GetIntegerStatus(NULL, fmi2DoStepStatus, &k) == fmi2Error);
    EXPECT(fmi2GetBooleanStatus(NULL, fmi2Terminated, &b) == fmi2Error);
    EXPECT(fmi2GetStringStatus(NULL, fmi2PendingStatus, &s) == fmi2Error);
    fmi2FreeInstance(NULL);
    EXPECT(fmi2Instantiate("x", fmi2CoSimulation, guid, "", NULL, fmi2False, fmi2False) == NULL);
    EXPECT(fmi2Instantiate("x", fmi2CoSimulation, NULL, "", &CALLBACKS2, fmi2False, fmi2False) ==
           NULL);
    EXPECT(fmi2Instantiate(NULL, fmi2ModelExchange, guid, NULL, &CALLBACKS2, fmi2False,
                           fmi2False) == NULL);
}

static void bad_calls2(void) {
    fmi2Component c =
        fmi2Instantiate("bad2", fmi2CoSimulation, guid, "", &CALLBACKS2, fmi2False, fmi2False);
    fmi2ValueReference vr = VR_F_EXT, v0 = VR_V0;
    fmi2Real x = 0, huge = 1e300, nan = NAN;
    EXPECT(fmi2DoStep(c, 0.0, 1e-9, fmi2True) == fmi2Error); /* not initialised */
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0, NAN, fmi2False, 0) == fmi2Error);
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0, INFINITY, fmi2False, 0) == fmi2Error);
    EXPECT(fmi2SetupExperiment(c, fmi2True, NAN, 0, fmi2False, 0) == fmi2Error);
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0, 0, fmi2True, NAN) == fmi2Error);
    EXPECT(fmi2GetReal(c, NULL, 1, &x) == fmi2Error);
    EXPECT(fmi2GetReal(c, &vr, 1, NULL) == fmi2Error);
    EXPECT(fmi2SetReal(c, NULL, 1, &x) == fmi2Error);
    EXPECT(fmi2SetReal(c, &v0, 1, &nan) == fmi2Error);
    EXPECT(fmi2SetDebugLogging(c, fmi2True, 1, NULL) == fmi2Error);
    EXPECT(fmi2GetFMUstate(c, NULL) == fmi2Error);
    EXPECT(fmi2SetFMUstate(c, NULL) == fmi2Error);
    EXPECT(fmi2SerializedFMUstateSize(c, NULL, NULL) == fmi2Error);
    EXPECT(fmi2DeSerializeFMUstate(c, NULL, 10, NULL) == fmi2Error);
    EXPECT(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &x) == fmi2Error); /* wrong state */
    fmi2FreeInstance(c);

    c = started2();
    EXPECT(fmi2DoStep(c, NAN, 1e-9, fmi2True) == fmi2Error);
    EXPECT(fmi2DoStep(c, INFINITY, 1e-9, fmi2True) == fmi2Error);
    EXPECT(fmi2DoStep(c, 0.0, NAN, fmi2True) == fmi2Error);
    EXPECT(fmi2DoStep(c, 0.0, INFINITY, fmi2True) == fmi2Error);
    EXPECT(fmi2DoStep(c, 0.0, -1e-9, fmi2True) == fmi2Error);
    EXPECT(fmi2DoStep(c, 5e-9, 1e-9, fmi2True) == fmi2Error);
    EXPECT(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, NULL) == fmi2Error);
    EXPECT(finite_outputs2(c));
    EXPECT(fmi2SetReal(c, &vr, 1, &huge) == fmi2OK); /* finite: accepted, but the step overflows */
    EXPECT(fmi2DoStep(c, 0.0, 1e-3, fmi2True) == fmi2Error);
    EXPECT(finite_outputs2(c));
    EXPECT(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &x) == fmi2OK && x == 0.0);
    EXPECT(fmi2Terminate(c) == fmi2OK);
    EXPECT(fmi2SetReal(c, &vr, 1, &x) == fmi2Error); /* terminated */
    EXPECT(fmi2Reset(c) == fmi2OK);
    fmi2FreeInstance(c);
}

/* Save, run, restore, rerun; serialise, then deserialise crafted copies of the bytes. */
static void states2(void) {
    fmi2Component c = started2();
    fmi2FMUstate state = NULL, back = NULL;
    fmi2Real first[N_REALS], again[N_REALS];
    size_t size = 0;
    for (int i = 0; i < 40; i++) EXPECT(fmi2DoStep(c, i * 1e-9, 1e-9, fmi2True) == fmi2OK);
    EXPECT(fmi2GetFMUstate(c, &state) == fmi2OK);
    for (int i = 40; i < 120; i++) EXPECT(fmi2DoStep(c, i * 1e-9, 1e-9, fmi2True) == fmi2OK);
    EXPECT(fmi2GetReal(c, REALS, N_REALS, first) == fmi2OK);
    EXPECT(fmi2SetFMUstate(c, state) == fmi2OK);
    for (int i = 40; i < 120; i++) EXPECT(fmi2DoStep(c, i * 1e-9, 1e-9, fmi2True) == fmi2OK);
    EXPECT(fmi2GetReal(c, REALS, N_REALS, again) == fmi2OK);
    EXPECT(memcmp(first, again, sizeof first) == 0);
    EXPECT(fmi2SerializedFMUstateSize(c, state, &size) == fmi2OK && size > 16);
    fmi2Byte *bytes = malloc(size), *crafted = malloc(size);
    EXPECT(fmi2SerializeFMUstate(c, state, bytes, size - 1) == fmi2Error);
    EXPECT(fmi2SerializeFMUstate(c, state, bytes, size) == fmi2OK);
    EXPECT(fmi2DeSerializeFMUstate(c, bytes, size - 1, &back) == fmi2Error && back == NULL);
    const double patterns[] = {NAN, INFINITY, -1e308, 1e300};
    int accepted = 0, refused = 0;
    for (size_t at = 8; at < size; at++) {
        for (int p = 0; p < 6; p++) {
            memcpy(crafted, bytes, size);
            if (p < 4 && at + sizeof(double) <= size)
                memcpy(crafted + at, &patterns[p], sizeof(double));
            else if (p == 4 && at + sizeof(int) <= size) {
                int minus = -1;
                memcpy(crafted + at, &minus, sizeof minus);
            } else
                crafted[at] = (fmi2Byte)(crafted[at] ^ 0x5A);
            if (fmi2DeSerializeFMUstate(c, crafted, size, &back) != fmi2OK) {
                refused++;
                continue;
            }
            accepted++;
            EXPECT(fmi2SetFMUstate(c, back) == fmi2OK);
            EXPECT(finite_outputs2(c));
            fmi2Real t = 0;
            if (fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &t) == fmi2OK) /* in Step Mode */
                fmi2DoStep(c, t, 1e-9, fmi2True); /* may be refused; must not produce NaN */
            EXPECT(finite_outputs2(c));
        }
    }
    EXPECT(refused > 0 && accepted > 0);
    fprintf(stderr, "crafted FMI 2.0 states: %d refused, %d accepted (all finite)\n", refused,
            accepted);
    EXPECT(fmi2FreeFMUstate(c, &back) == fmi2OK && back == NULL);
    EXPECT(fmi2FreeFMUstate(c, &state) == fmi2OK && state == NULL);
    free(bytes), free(crafted);
    fmi2FreeInstance(c);
}

/* A bound pair (slow approach, strong adhesion) asked for 1000 s in one step: the budget ends
 * it. */
static void budget2(void) {
    fmi2Component c =
        fmi2Instantiate("budget2", fmi2CoSimulation, guid, "", &CALLBACKS2, fmi2False, fmi2False);
    fmi2ValueReference vr = VR_V0;
    fmi2Real slow = 1e-3;
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0) == fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c) == fmi2OK);
    EXPECT(fmi2SetReal(c, &vr, 1, &slow) == fmi2OK);
    EXPECT(fmi2ExitInitializationMode(c) == fmi2OK);
    EXPECT(fmi2DoStep(c, 0.0, 1000.0, fmi2True) == fmi2Error);
    EXPECT(finite_outputs2(c));
    fmi2FreeInstance(c);
}

/* A restored n_contacts of INT_MAX (found as the one aligned int reading 1 in flight after the
 * first contact whose change is accepted): the next contact must be an error, not a signed
 * overflow (which -fsanitize=undefined aborts on). */
static void counter2(void) {
    fmi2Component c =
        fmi2Instantiate("counter2", fmi2CoSimulation, guid, "", &CALLBACKS2, fmi2False, fmi2False);
    fmi2ValueReference gamma = VR_GAMMA, force = VR_F_EXT, n_vr = VR_N_CONTACTS,
                       in_vr = VR_IN_CONTACT;
    fmi2Real zero = 0.0, press = 1e-6, t = 0.0;
    fmi2Integer n = 0;
    fmi2Boolean in = fmi2False;
    fmi2FMUstate state = NULL, crafted = NULL;
    fmi2Status status = fmi2OK;
    size_t size = 0;
    int found = 0, k;
    EXPECT(fmi2SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0) == fmi2OK);
    EXPECT(fmi2EnterInitializationMode(c) == fmi2OK);
    EXPECT(fmi2SetReal(c, &gamma, 1, &zero) == fmi2OK); /* Hertz: pressed, it bounces */
    EXPECT(fmi2ExitInitializationMode(c) == fmi2OK);
    EXPECT(fmi2SetReal(c, &force, 1, &press) == fmi2OK);
    for (k = 0; k < 100000 && !(n == 1 && !in); k++, t += 1e-9) {
        EXPECT(fmi2DoStep(c, t, 1e-9, fmi2True) == fmi2OK);
        EXPECT(fmi2GetInteger(c, &n_vr, 1, &n) == fmi2OK);
        EXPECT(fmi2GetBoolean(c, &in_vr, 1, &in) == fmi2OK);
    }
    EXPECT(n == 1 && !in);
    EXPECT(fmi2GetFMUstate(c, &state) == fmi2OK);
    EXPECT(fmi2SerializedFMUstateSize(c, state, &size) == fmi2OK);
    fmi2Byte *bytes = malloc(size);
    EXPECT(fmi2SerializeFMUstate(c, state, bytes, size) == fmi2OK);
    for (size_t at = 8; at + sizeof(int) <= size; at += sizeof(int)) { /* the fields are aligned */
        int value, max = INT_MAX;
        memcpy(&value, bytes + at, sizeof value);
        if (value != 1) continue;
        memcpy(bytes + at, &max, sizeof max);
        if (fmi2DeSerializeFMUstate(c, bytes, size, &crafted) == fmi2OK) found++;
        memcpy(bytes + at, &value, sizeof value);
    }
    EXPECT(found == 1 && fmi2SetFMUstate(c, crafted) == fmi2OK);
    EXPECT(fmi2GetInteger(c, &n_vr, 1, &n) == fmi2OK && n == INT_MAX);
    for (k = 0; k < 100000 && status == fmi2OK; k++, t += 1e-9)
        status = fmi2DoStep(c, t, 1e-9, fmi2True);
    EXPECT(status == fmi2Error && finite_outputs2(c));
    EXPECT(fmi2GetInteger(c, &n_vr, 1, &n) == fmi2OK && n == INT_MAX);
    EXPECT(fmi2FreeFMUstate(c, &crafted) == fmi2OK && fmi2FreeFMUstate(c, &state) == fmi2OK);
    free(bytes);
    fmi2FreeInstance(c);
}

/* The default impact from t0 = 1e8 s: the same variables as from 0, bit for bit, but for the time
 * (only the step sizes reach the integration). */
static void start_time2(void) {
    fmi2Real r0[N_REALS], r8[N_REALS];
    const double starts[2] = {0.0, 1e8};
    for (int i = 0; i < 2; i++) {
        fmi2Component c = fmi2Instantiate("start2", fmi2CoSimulation, guid, "", &CALLBACKS2,
                                          fmi2False, fmi2False);
        EXPECT(fmi2SetupExperiment(c, fmi2False, 0, starts[i], fmi2False, 0) == fmi2OK);
        EXPECT(fmi2EnterInitializationMode(c) == fmi2OK);
        EXPECT(fmi2ExitInitializationMode(c) == fmi2OK);
        for (int k = 0; k < 120; k++)
            EXPECT(fmi2DoStep(c, starts[i] + k * 1e-9, 1e-9, fmi2True) == fmi2OK);
        EXPECT(fmi2GetReal(c, REALS, N_REALS, i ? r8 : r0) == fmi2OK);
        fmi2FreeInstance(c);
    }
    for (size_t i = 0; i < N_REALS; i++) /* all but the time itself */
        EXPECT(REALS[i] == VR_TIME || memcmp(&r0[i], &r8[i], sizeof r0[i]) == 0);
}

/* --- FMI 3.0 ---------------------------------------------------------------------------------- */

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message) {
    (void)env;
    EXPECT(category && message && message[0]);
    if (status == fmi3Error) errors_logged++;
}

static fmi3Instance started3(fmi3Boolean events) {
    fmi3Instance c = fmi3InstantiateCoSimulation("host3", guid, NULL, fmi3False, fmi3False, events,
                                                 events, NULL, 0, NULL, logger3, NULL);
    EXPECT(c != NULL);
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK);
    EXPECT(fmi3ExitInitializationMode(c) == fmi3OK);
    if (events) EXPECT(fmi3EnterStepMode(c) == fmi3OK);
    return c;
}

static int finite_outputs3(fmi3Instance c) {
    fmi3Float64 r[N_REALS];
    fmi3ValueReference n_vr = VR_N_CONTACTS;
    fmi3Int32 n = -1;
    if (fmi3GetFloat64(c, REALS, N_REALS, r, N_REALS) != fmi3OK ||
        fmi3GetInt32(c, &n_vr, 1, &n, 1) != fmi3OK)
        return 0;
    for (size_t i = 0; i < N_REALS; i++)
        if (!isfinite(r[i])) return 0;
    return n >= 0;
}

static void null_instance3(void) {
    fmi3ValueReference vr = 50;
    fmi3Float64 x = 0;
    fmi3Float32 f = 0;
    fmi3Int8 i8 = 0;
    fmi3UInt8 u8 = 0;
    fmi3Int16 i16 = 0;
    fmi3UInt16 u16 = 0;
    fmi3Int32 i32 = 0;
    fmi3UInt32 u32 = 0;
    fmi3Int64 i64 = 0;
    fmi3UInt64 u64 = 0;
    fmi3Boolean b = 0;
    fmi3String s = NULL;
    fmi3Binary bin = NULL;
    fmi3Clock clk = 0;
    fmi3IntervalQualifier q;
    fmi3DependencyKind kind;
    fmi3FMUState state = NULL;
    size_t size = 0, index = 0;
    fmi3Byte bytes[8] = {0};
    EXPECT(fmi3SetDebugLogging(NULL, fmi3True, 0, NULL) == fmi3Error);
    EXPECT(fmi3EnterInitializationMode(NULL, fmi3False, 0, 0, fmi3False, 0) == fmi3Error);
    EXPECT(fmi3ExitInitializationMode(NULL) == fmi3Error);
    EXPECT(fmi3EnterEventMode(NULL) == fmi3Error);
    EXPECT(fmi3Terminate(NULL) == fmi3Error);
    EXPECT(fmi3Reset(NULL) == fmi3Error);
    EXPECT(fmi3GetFloat32(NULL, &vr, 1, &f, 1) == fmi3Error);
    EXPECT(fmi3GetFloat64(NULL, &vr, 1, &x, 1) == fmi3Error);
    EXPECT(fmi3GetInt8(NULL, &vr, 1, &i8, 1) == fmi3Error);
    EXPECT(fmi3GetUInt8(NULL, &vr, 1, &u8, 1) == fmi3Error);
    EXPECT(fmi3GetInt16(NULL, &vr, 1, &i16, 1) == fmi3Error);
    EXPECT(fmi3GetUInt16(NULL, &vr, 1, &u16, 1) == fmi3Error);
    EXPECT(fmi3GetInt32(NULL, &vr, 1, &i32, 1) == fmi3Error);
    EXPECT(fmi3GetUInt32(NULL, &vr, 1, &u32, 1) == fmi3Error);
    EXPECT(fmi3GetInt64(NULL, &vr, 1, &i64, 1) == fmi3Error);
    EXPECT(fmi3GetUInt64(NULL, &vr, 1, &u64, 1) == fmi3Error);
    EXPECT(fmi3GetBoolean(NULL, &vr, 1, &b, 1) == fmi3Error);
    EXPECT(fmi3GetString(NULL, &vr, 1, &s, 1) == fmi3Error);
    EXPECT(fmi3GetBinary(NULL, &vr, 1, &size, &bin, 1) == fmi3Error);
    EXPECT(fmi3GetClock(NULL, &vr, 1, &clk) == fmi3Error);
    EXPECT(fmi3SetFloat32(NULL, &vr, 1, &f, 1) == fmi3Error);
    EXPECT(fmi3SetFloat64(NULL, &vr, 1, &x, 1) == fmi3Error);
    EXPECT(fmi3SetInt8(NULL, &vr, 1, &i8, 1) == fmi3Error);
    EXPECT(fmi3SetUInt8(NULL, &vr, 1, &u8, 1) == fmi3Error);
    EXPECT(fmi3SetInt16(NULL, &vr, 1, &i16, 1) == fmi3Error);
    EXPECT(fmi3SetUInt16(NULL, &vr, 1, &u16, 1) == fmi3Error);
    EXPECT(fmi3SetInt32(NULL, &vr, 1, &i32, 1) == fmi3Error);
    EXPECT(fmi3SetUInt32(NULL, &vr, 1, &u32, 1) == fmi3Error);
    EXPECT(fmi3SetInt64(NULL, &vr, 1, &i64, 1) == fmi3Error);
    EXPECT(fmi3SetUInt64(NULL, &vr, 1, &u64, 1) == fmi3Error);
    EXPECT(fmi3SetBoolean(NULL, &vr, 1, &b, 1) == fmi3Error);
    EXPECT(fmi3SetString(NULL, &vr, 1, &s, 1) == fmi3Error);
    EXPECT(fmi3SetBinary(NULL, &vr, 1, &size, &bin, 1) == fmi3Error);
    EXPECT(fmi3SetClock(NULL, &vr, 1, &clk) == fmi3Error);
    EXPECT(fmi3GetNumberOfVariableDependencies(NULL, vr, &size) == fmi3Error);
    EXPECT(fmi3GetVariableDependencies(NULL, vr, &index, &vr, &index, &kind, 1) == fmi3Error);
    EXPECT(fmi3GetFMUState(NULL, &state) == fmi3Error);
    EXPECT(fmi3SetFMUState(NULL, state) == fmi3Error);
    EXPECT(fmi3FreeFMUState(NULL, &state) == fmi3Error);
    EXPECT(fmi3SerializedFMUStateSize(NULL, state, &size) == fmi3Error);
    EXPECT(fmi3SerializeFMUState(NULL, state, bytes, sizeof bytes) == fmi3Error);
    EXPECT(fmi3DeserializeFMUState(NULL, bytes, sizeof bytes, &state) == fmi3Error);
    EXPECT(fmi3GetDirectionalDerivative(NULL, &vr, 1, &vr, 1, &x, 1, &x, 1) == fmi3Error);
    EXPECT(fmi3GetAdjointDerivative(NULL, &vr, 1, &vr, 1, &x, 1, &x, 1) == fmi3Error);
    EXPECT(fmi3EnterConfigurationMode(NULL) == fmi3Error);
    EXPECT(fmi3ExitConfigurationMode(NULL) == fmi3Error);
    EXPECT(fmi3GetIntervalDecimal(NULL, &vr, 1, &x, &q) == fmi3Error);
    EXPECT(fmi3GetIntervalFraction(NULL, &vr, 1, &u64, &u64, &q) == fmi3Error);
    EXPECT(fmi3GetShiftDecimal(NULL, &vr, 1, &x) == fmi3Error);
    EXPECT(fmi3GetShiftFraction(NULL, &vr, 1, &u64, &u64) == fmi3Error);
    EXPECT(fmi3SetIntervalDecimal(NULL, &vr, 1, &x) == fmi3Error);
    EXPECT(fmi3SetIntervalFraction(NULL, &vr, 1, &u64, &u64) == fmi3Error);
    EXPECT(fmi3SetShiftDecimal(NULL, &vr, 1, &x) == fmi3Error);
    EXPECT(fmi3SetShiftFraction(NULL, &vr, 1, &u64, &u64) == fmi3Error);
    EXPECT(fmi3EvaluateDiscreteStates(NULL) == fmi3Error);
    EXPECT(fmi3UpdateDiscreteStates(NULL, &b, &b, &b, &b, &b, &x) == fmi3Error);
    EXPECT(fmi3EnterContinuousTimeMode(NULL) == fmi3Error);
    EXPECT(fmi3CompletedIntegratorStep(NULL, fmi3True, &b, &b) == fmi3Error);
    EXPECT(fmi3SetTime(NULL, 0.0) == fmi3Error);
    EXPECT(fmi3SetContinuousStates(NULL, &x, 1) == fmi3Error);
    EXPECT(fmi3GetContinuousStateDerivatives(NULL, &x, 1) == fmi3Error);
    EXPECT(fmi3GetEventIndicators(NULL, &x, 1) == fmi3Error);
    EXPECT(fmi3GetContinuousStates(NULL, &x, 1) == fmi3Error);
    EXPECT(fmi3GetNominalsOfContinuousStates(NULL, &x, 1) == fmi3Error);
    EXPECT(fmi3GetNumberOfEventIndicators(NULL, &size) == fmi3Error);
    EXPECT(fmi3GetNumberOfContinuousStates(NULL, &size) == fmi3Error);
    EXPECT(fmi3EnterStepMode(NULL) == fmi3Error);
    EXPECT(fmi3GetOutputDerivatives(NULL, &vr, 1, &i32, &x, 1) == fmi3Error);
    EXPECT(fmi3DoStep(NULL, 0.0, 1e-9, fmi3True, &b, &b, &b, &x) == fmi3Error);
    EXPECT(fmi3ActivateModelPartition(NULL, vr, 0.0) == fmi3Error);
    fmi3FreeInstance(NULL);
    EXPECT(fmi3InstantiateCoSimulation(NULL, NULL, NULL, 0, 0, 0, 0, NULL, 0, NULL, NULL, NULL) ==
           NULL);
    EXPECT(fmi3InstantiateModelExchange(NULL, guid, NULL, 0, 0, NULL, NULL) == NULL);
    EXPECT(fmi3InstantiateScheduledExecution(NULL, guid, NULL, 0, 0, NULL, NULL, NULL, NULL,
                                             NULL) == NULL);
}

static void bad_calls3(void) {
    fmi3Instance c =
        fmi3InstantiateCoSimulation("bad3", guid, NULL, 0, 0, 0, 0, NULL, 0, NULL, logger3, NULL);
    fmi3ValueReference vr = VR_F_EXT;
    fmi3Float64 x = 0, huge = 1e300, last = -1;
    fmi3Boolean b1, b2, b3;
    EXPECT(fmi3DoStep(c, 0.0, 1e-9, fmi3True, &b1, &b2, &b3, &last) ==
           fmi3Error); /* not initialised */
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0, NAN, fmi3False, 0) == fmi3Error);
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0, -INFINITY, fmi3False, 0) == fmi3Error);
    EXPECT(fmi3GetFloat64(c, &vr, 1, &x, 2) == fmi3Error); /* nValues != nValueReferences */
    EXPECT(fmi3GetFloat64(c, &vr, 1, NULL, 1) == fmi3Error);
    EXPECT(fmi3SetFloat64(c, NULL, 1, &x, 1) == fmi3Error);
    EXPECT(fmi3GetFMUState(c, NULL) == fmi3Error);
    EXPECT(fmi3SerializedFMUStateSize(c, NULL, NULL) == fmi3Error);
    EXPECT(fmi3EnterStepMode(c) == fmi3Error); /* wrong state */
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0, 0, fmi3False, 0) == fmi3OK);
    EXPECT(fmi3ExitInitializationMode(c) == fmi3OK);
    EXPECT(fmi3DoStep(c, 0.0, 1e-9, fmi3True, NULL, &b2, &b3, &last) == fmi3Error);
    EXPECT(fmi3DoStep(c, 0.0, 1e-9, fmi3True, &b1, &b2, &b3, NULL) == fmi3Error);
    EXPECT(fmi3DoStep(c, NAN, 1e-9, fmi3True, &b1, &b2, &b3, &last) == fmi3Error);
    EXPECT(fmi3DoStep(c, 0.0, -INFINITY, fmi3True, &b1, &b2, &b3, &last) == fmi3Error);
    EXPECT(fmi3EnterEventMode(c) == fmi3Error); /* eventModeUsed = false */
    EXPECT(fmi3UpdateDiscreteStates(c, NULL, NULL, NULL, NULL, NULL, NULL) == fmi3Error);
    EXPECT(fmi3SetFloat64(c, &vr, 1, &huge, 1) == fmi3OK);
    EXPECT(fmi3DoStep(c, 0.0, 1e-3, fmi3True, &b1, &b2, &b3, &last) == fmi3Error);
    EXPECT(finite_outputs3(c));
    EXPECT(fmi3Terminate(c) == fmi3OK);
    fmi3FreeInstance(c);
}

static void states3(void) {
    fmi3Instance c = started3(fmi3True);
    fmi3FMUState state = NULL, back = NULL;
    fmi3Float64 first[N_REALS], again[N_REALS], last;
    fmi3Boolean event, stop, early;
    size_t size = 0;
    double t = 0.0;
    while (t < 1.2e-7) { /* early returns at contact and separation, event mode after each */
        EXPECT(fmi3DoStep(c, t, 1.2e-7 - t, fmi3True, &event, &stop, &early, &last) == fmi3OK);
        t = last;
        if (event) {
            fmi3Boolean need, term, nominals, values, defined;
            fmi3Float64 next;
            EXPECT(fmi3EnterEventMode(c) == fmi3OK);
            EXPECT(fmi3UpdateDiscreteStates(c, &need, &term, &nominals, &values, &defined, &next) ==
                   fmi3OK);
            EXPECT(fmi3GetFMUState(c, &state) == fmi3OK); /* saved in Event Mode */
            EXPECT(fmi3EnterStepMode(c) == fmi3OK);
        }
    }
    EXPECT(fmi3GetFloat64(c, REALS, N_REALS, first, N_REALS) == fmi3OK);
    EXPECT(fmi3SerializedFMUStateSize(c, state, &size) == fmi3OK);
    fmi3Byte *bytes = malloc(size);
    EXPECT(fmi3SerializeFMUState(c, state, bytes, size) == fmi3OK);
    EXPECT(fmi3DeserializeFMUState(c, bytes, size, &back) == fmi3OK);
    EXPECT(fmi3SetFMUState(c, back) == fmi3OK);
    EXPECT(fmi3EnterStepMode(c) == fmi3OK);
    fmi3ValueReference time_vr = VR_TIME;
    EXPECT(fmi3GetFloat64(c, &time_vr, 1, &t, 1) == fmi3OK);
    EXPECT(fmi3DoStep(c, t, 1.2e-7 - t, fmi3True, &event, &stop, &early, &last) == fmi3OK &&
           last == 1.2e-7);
    EXPECT(fmi3GetFloat64(c, REALS, N_REALS, again, N_REALS) == fmi3OK);
    EXPECT(memcmp(first, again, sizeof first) == 0);
    bytes[size / 2] ^= 0x40;
    fmi3DeserializeFMUState(c, bytes, size, &back); /* refused or valid, never a crash */
    EXPECT(fmi3FreeFMUState(c, &back) == fmi3OK && fmi3FreeFMUState(c, &state) == fmi3OK);
    free(bytes);
    EXPECT(fmi3Terminate(c) == fmi3OK);
    fmi3FreeInstance(c);
}

/* With earlyReturnAllowed, a step the budget cannot finish returns early, with status OK. */
static void budget3(void) {
    fmi3Instance c = fmi3InstantiateCoSimulation("budget3", guid, NULL, 0, 0, 0, fmi3True, NULL, 0,
                                                 NULL, logger3, NULL);
    fmi3ValueReference vr = VR_V0;
    fmi3Float64 slow = 1e-3, last = 0, t = 0;
    fmi3Boolean event, stop, early = fmi3False;
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0, 0, fmi3False, 0) == fmi3OK);
    EXPECT(fmi3SetFloat64(c, &vr, 1, &slow, 1) == fmi3OK);
    EXPECT(fmi3ExitInitializationMode(c) == fmi3OK);
    EXPECT(fmi3DoStep(c, 0.0, 2e-6, fmi3True, &event, &stop, &early, &last) ==
           fmi3OK); /* to the contact */
    EXPECT(early && last > 0.0 && last < 2e-6);
    t = last; /* the pair is bound from here on: no event ends the next step, only the budget */
    EXPECT(fmi3DoStep(c, t, 1000.0 - t, fmi3True, &event, &stop, &early, &last) == fmi3OK);
    EXPECT(early && last > t && last < 1000.0);
    EXPECT(finite_outputs3(c));
    fmi3FreeInstance(c);
}

/* A bound pair at 0.97 v_s (the default v0 is 2 v_s) with rtol = 1e-4 and steps of 1 us: its
 * integration lets it escape, which the separation's energy check turns into an error, with the
 * state kept. */
static void loose3(void) {
    fmi3Instance c = fmi3InstantiateCoSimulation("loose3", guid, NULL, 0, 0, 0, 0, NULL, 0, NULL,
                                                 logger3, NULL);
    fmi3ValueReference vr[2] = {VR_V0, VR_RTOL}, e_vr = VR_E_N;
    fmi3Float64 values[2], last, e_n = -1;
    fmi3Boolean event, stop, early;
    fmi3Status status = fmi3OK;
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0, 0, fmi3False, 0) == fmi3OK);
    EXPECT(fmi3GetFloat64(c, vr, 1, values, 1) == fmi3OK);
    values[0] *= 0.97 / 2.0, values[1] = 1e-4;
    EXPECT(fmi3SetFloat64(c, vr, 2, values, 2) == fmi3OK);
    EXPECT(fmi3ExitInitializationMode(c) == fmi3OK);
    for (int k = 0; k < 5 && status == fmi3OK; k++)
        status = fmi3DoStep(c, k * 1e-6, 1e-6, fmi3True, &event, &stop, &early, &last);
    EXPECT(status == fmi3Error && finite_outputs3(c));
    EXPECT(fmi3GetFloat64(c, &e_vr, 1, &e_n, 1) == fmi3OK && e_n == 0.0);
    fmi3FreeInstance(c);
}

/* --- many instances at once ------------------------------------------------------------------- */

static void many_instances(void) {
    enum { N = 200 };
    fmi2Component a[N];
    fmi3Instance b[N];
    fmi2ValueReference v0 = VR_V0;
    for (int i = 0; i < N; i++) {
        fmi2Real v = 0.02 + 1e-4 * i;
        a[i] =
            fmi2Instantiate("many2", fmi2CoSimulation, guid, "", &CALLBACKS2, fmi2False, fmi2False);
        b[i] = fmi3InstantiateCoSimulation("many3", guid, NULL, 0, 0, 0, 0, NULL, 0, NULL, logger3,
                                           NULL);
        EXPECT(a[i] && b[i]);
        EXPECT(fmi2SetupExperiment(a[i], fmi2False, 0, 0, fmi2False, 0) == fmi2OK &&
               fmi2EnterInitializationMode(a[i]) == fmi2OK);
        EXPECT(fmi2SetReal(a[i], &v0, 1, &v) == fmi2OK &&
               fmi2ExitInitializationMode(a[i]) == fmi2OK);
        EXPECT(fmi3EnterInitializationMode(b[i], 0, 0, 0, 0, 0) == fmi3OK &&
               fmi3SetFloat64(b[i], &v0, 1, &v, 1) == fmi3OK);
        EXPECT(fmi3ExitInitializationMode(b[i]) == fmi3OK);
    }
    for (int k = 0; k < 30; k++)
        for (int i = 0; i < N; i++) {
            fmi3Boolean e, s, early;
            fmi3Float64 last;
            EXPECT(fmi2DoStep(a[i], k * 5e-9, 5e-9, fmi2True) == fmi2OK);
            EXPECT(fmi3DoStep(b[i], k * 5e-9, 5e-9, fmi3True, &e, &s, &early, &last) == fmi3OK);
        }
    for (int i = 0; i < N; i++) {
        fmi2Real x2;
        fmi3Float64 x3;
        fmi2ValueReference alpha = 50;
        EXPECT(fmi2GetReal(a[i], &alpha, 1, &x2) == fmi2OK &&
               fmi3GetFloat64(b[i], &alpha, 1, &x3, 1) == fmi3OK);
        EXPECT(x2 == x3); /* the same model through both interfaces */
        fmi2FreeInstance(a[i]);
        fmi3FreeInstance(b[i]);
    }
}

int main(int argc, char **argv) {
    if (argc < 2) return 2;
    guid = argv[1];
    null_instance2();
    bad_calls2();
    states2();
    budget2();
    counter2();
    start_time2();
    null_instance3();
    bad_calls3();
    states3();
    budget3();
    loose3();
    many_instances();
    EXPECT(errors_logged > 20); /* refusals are logged, even with logging off */
    if (failures) {
        fprintf(stderr, "%d expectations failed\n", failures);
        return 1;
    }
    printf("clean\n");
    return 0;
}
