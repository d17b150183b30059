/*
 * PiPlant: an FMI 2.0 Co-Simulation FMU of a PI controller on a first-order plant, the
 * foreign FMU the tuner's tests tune.
 *
 *   plant       dx/dt = -x/tau + (K/tau) u        x(0) = x0
 *   controller  u = kp e + ki xi,  dxi/dt = e,    e = r - x,  xi(0) = 0
 *   figures     ise = integral of e^2 dt,  isu = integral of u^2 dt (states, from 0)
 *
 * fmi2DoStep integrates the four states with the classical fixed-step RK4 over substeps of at
 * most MAX_SUBSTEP s (a communication step h is cut into ceil(h / MAX_SUBSTEP) equal
 * substeps). The parameters are set before initialisation (variability "fixed"); tau must be
 * positive and every parameter finite, or fmi2ExitInitializationMode fails with a message.
 * Model Exchange is not provided: its functions return fmi2Error, and with -DPI_PLANT_CS_ONLY
 * (build.sh --cs-only) they are not exported at all, as a Co-Simulation-only FMU may do.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{5f0c2b1e-9a47-4c1e-8d3f-1b2c3d4e5f60}"
#define MAX_SUBSTEP 1e-3

enum { VR_TAU, VR_K, VR_KP, VR_KI, VR_R, VR_X0, VR_X, VR_E, VR_U, VR_ISE, VR_ISU, N_VR };
enum { N_PARAMS = VR_X0 + 1 };

typedef enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED, FAILED } Mode;

typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    Mode mode;
    double p[N_PARAMS];
    /* x, xi, ise, isu */
    double s[4];
    double time;
} Instance;

static const double defaults[N_PARAMS] = {1.0, 2.0, 1.0, 0.5, 1.0, 0.0};

static void say(Instance *c, fmi2Status st, const char *msg) {
    if (c->cb.logger) {
        c->cb.logger(c->cb.componentEnvironment, c->name, st, st == fmi2OK ? "info" : "error",
                     "%s", msg);
    }
}

static fmi2Status fail(Instance *c, const char *msg) {
    say(c, fmi2Error, msg);
    return fmi2Error;
}

static void derivatives(const double *p, const double *s, double *ds) {
    double e = p[VR_R] - s[0];
    double u = p[VR_KP] * e + p[VR_KI] * s[1];
    ds[0] = (-s[0] + p[VR_K] * u) / p[VR_TAU];
    ds[1] = e;
    ds[2] = e * e;
    ds[3] = u * u;
}

static void rk4(const double *p, double *s, double h) {
    double k1[4], k2[4], k3[4], k4[4], t[4];
    int i;
    derivatives(p, s, k1);
    for (i = 0; i < 4; i++) t[i] = s[i] + 0.5 * h * k1[i];
    derivatives(p, t, k2);
    for (i = 0; i < 4; i++) t[i] = s[i] + 0.5 * h * k2[i];
    derivatives(p, t, k3);
    for (i = 0; i < 4; i++) t[i] = s[i] + h * k3[i];
    derivatives(p, t, k4);
    for (i = 0; i < 4; i++) s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static double value(const Instance *c, fmi2ValueReference vr) {
    double e = c->p[VR_R] - c->s[0];
    switch (vr) {
    case VR_X: return c->s[0];
    case VR_E: return e;
    case VR_U: return c->p[VR_KP] * e + c->p[VR_KI] * c->s[1];
    case VR_ISE: return c->s[2];
    case VR_ISU: return c->s[3];
    default: return c->p[vr];
    }
}

static void reset_states(Instance *c) {
    c->s[0] = c->p[VR_X0];
    c->s[1] = 0.0;
    c->s[2] = 0.0;
    c->s[3] = 0.0;
    c->time = 0.0;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    Instance *c;
    (void)resources; (void)visible; (void)logging;
    if (!cb || !name) return NULL;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, GUID) != 0) {
        if (cb->logger) {
            cb->logger(cb->componentEnvironment, name, fmi2Error, "error", "%s",
                       type != fmi2CoSimulation ? "PiPlant provides Co-Simulation only"
                                                : "GUID mismatch");
        }
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    memcpy((void *)&c->cb, cb, sizeof(*cb));
    strncpy(c->name, name, sizeof(c->name) - 1);
    memcpy(c->p, defaults, sizeof(defaults));
    reset_states(c);
    c->mode = INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDef, fmi2Real stop) {
    Instance *m = (Instance *)c;
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    if (m->mode != INSTANTIATED) return fail(m, "fmi2SetupExperiment: not in instantiated mode");
    if (start != 0.0) return fail(m, "fmi2SetupExperiment: the start time must be 0");
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *m = (Instance *)c;
    if (m->mode != INSTANTIATED) return fail(m, "fmi2EnterInitializationMode: wrong mode");
    m->mode = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *m = (Instance *)c;
    int i;
    char msg[160];
    if (m->mode != INITIALIZATION) return fail(m, "fmi2ExitInitializationMode: wrong mode");
    for (i = 0; i < N_PARAMS; i++) {
        if (!isfinite(m->p[i])) {
            snprintf(msg, sizeof msg, "parameter with value reference %d is not finite", i);
            m->mode = FAILED;
            return fail(m, msg);
        }
    }
    if (!(m->p[VR_TAU] > 0.0)) {
        snprintf(msg, sizeof msg, "tau = %g: must be > 0 s", m->p[VR_TAU]);
        m->mode = FAILED;
        return fail(m, msg);
    }
    reset_states(m);
    m->mode = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ((Instance *)c)->mode = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *m = (Instance *)c;
    memcpy(m->p, defaults, sizeof(defaults));
    reset_states(m);
    m->mode = INSTANTIATED;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *m = (Instance *)c;
    size_t i;
    if (m->mode == INSTANTIATED) {
        /* Outputs follow the parameters set so far. */
        reset_states(m);
    }
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_VR) return fail(m, "fmi2GetReal: unknown value reference");
        v[i] = value(m, vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    Instance *m = (Instance *)c;
    size_t i;
    if (m->mode != INSTANTIATED && m->mode != INITIALIZATION) {
        return fail(m, "fmi2SetReal: the parameters are fixed after initialisation");
    }
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_PARAMS) return fail(m, "fmi2SetReal: not a parameter");
    }
    for (i = 0; i < n; i++) m->p[vr[i]] = v[i];
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Instance *m = (Instance *)c;
    long n, k;
    double dt;
    (void)noSetPrior;
    if (m->mode != STEPPING) return fail(m, "fmi2DoStep: not initialised");
    if (!(h > 0.0)) return fail(m, "fmi2DoStep: the step must be > 0");
    if (fabs(t - m->time) > 1e-9 * (1.0 + fabs(t))) {
        return fail(m, "fmi2DoStep: the communication point is not the FMU's time");
    }
    n = (long)ceil(h / MAX_SUBSTEP - 1e-9);
    if (n < 1) n = 1;
    dt = h / (double)n;
    for (k = 0; k < n; k++) rk4(m->p, m->s, dt);
    m->time = t + h;
    if (!(isfinite(m->s[0]) && isfinite(m->s[1]) && isfinite(m->s[2]) && isfinite(m->s[3]))) {
        say(m, fmi2Discard, "the states left the finite numbers");
        return fmi2Discard;
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    Instance *m = (Instance *)c;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = m->time;
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)c; (void)s;
    *v = fmi2OK;
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    Instance *m = (Instance *)c;
    if (s != fmi2Terminated) return fmi2Discard;
    *v = m->mode == TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)c; (void)s; (void)v;
    return fmi2Discard;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return fail((Instance *)c, "no asynchronous steps"); }

/* No Integer, Boolean or String variables. */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    (void)vr; (void)v;
    return n ? fail((Instance *)c, "PiPlant has no Integer variables") : fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)v;
    return n ? fail((Instance *)c, "PiPlant has no Boolean variables") : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v;
    return n ? fail((Instance *)c, "PiPlant has no String variables") : fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v;
    return n ? fail((Instance *)c, "PiPlant has no Integer variables") : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v;
    return n ? fail((Instance *)c, "PiPlant has no Boolean variables") : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v;
    return n ? fail((Instance *)c, "PiPlant has no String variables") : fmi2OK;
}

/* Not provided (canGetAndSetFMUstate, canSerializeFMUstate and the derivatives are false). */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return fail((Instance *)c, "FMU state is not provided");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    (void)s;
    return fail((Instance *)c, "FMU state is not provided");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return fail((Instance *)c, "FMU state is not provided");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n;
    return fail((Instance *)c, "FMU state is not provided");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n;
    return fail((Instance *)c, "FMU state is not provided");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)b; (void)n; (void)s;
    return fail((Instance *)c, "FMU state is not provided");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return fail((Instance *)c, "directional derivatives are not provided");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer o[], const fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v;
    return fail((Instance *)c, "PiPlant has no inputs");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer o[], fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v;
    return fail((Instance *)c, "output derivatives are not provided");
}

#ifndef PI_PLANT_CS_ONLY
/* Model Exchange: not provided. */
static fmi2Status no_me(fmi2Component c) { return fail((Instance *)c, "Model Exchange is not provided"); }
fmi2Status fmi2EnterEventMode(fmi2Component c) { return no_me(c); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) { (void)e; return no_me(c); }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return no_me(c); }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean a, fmi2Boolean *b, fmi2Boolean *d) {
    (void)a; (void)b; (void)d;
    return no_me(c);
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { (void)t; return no_me(c); }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    (void)x; (void)n;
    return no_me(c);
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real d[], size_t n) { (void)d; (void)n; return no_me(c); }
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) { (void)z; (void)n; return no_me(c); }
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) { (void)x; (void)n; return no_me(c); }
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    (void)x; (void)n;
    return no_me(c);
}
#endif
