/*
 * fmi_layer.c - instance life cycle, mode checks, logging, variable access,
 * Model Exchange state access, the Co-Simulation step and FMU state copies.
 * Nothing here depends on the FMI version or on the equations.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi_layer.h"

static const char *const CATEGORIES[] = { "logStatusError", "logCalls" };
#define N_CATEGORIES (sizeof(CATEGORIES) / sizeof(CATEGORIES[0]))

void layer_log(Instance *inst, int status, const char *category,
               const char *fmt, ...)
{
    char message[512];
    va_list args;
    if (!inst || !inst->emit) return;
    if (status == ST_OK && !inst->logging) return;
    va_start(args, fmt);
    vsnprintf(message, sizeof(message), fmt, args);
    va_end(args);
    inst->emit(inst, status, category, message);
}

#define FAIL(inst, ...) \
    (layer_log((inst), ST_ERROR, "logStatusError", __VA_ARGS__), ST_ERROR)

Instance *layer_new(const char *name, Interface iface, const char *token,
                    EmitFn emit, void *env, AnyFn logger, int logging)
{
    Instance *inst;
    Instance probe;            /* lets us log before anything is allocated */
    memset(&probe, 0, sizeof(probe));
    probe.name = (char *)(name ? name : "?");
    probe.emit = emit;
    probe.env = env;
    probe.logger = logger;
    if (!name || !*name) {
        (void)FAIL(&probe, "instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (!token || strcmp(token, INSTANTIATION_TOKEN) != 0) {
        (void)FAIL(&probe, "instantiate: token %s does not match this binary's %s",
             token ? token : "(null)", INSTANTIATION_TOKEN);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) {
        (void)FAIL(&probe, "instantiate: out of memory");
        return NULL;
    }
    inst->name = (char *)malloc(strlen(name) + 1);
    if (!inst->name) {
        free(inst);
        (void)FAIL(&probe, "instantiate: out of memory");
        return NULL;
    }
    strcpy(inst->name, name);
    inst->iface = iface;
    inst->mode = MODE_INSTANTIATED;
    inst->emit = emit;
    inst->env = env;
    inst->logger = logger;
    inst->logging = logging;
    model_defaults(inst->v);
    return inst;
}

void layer_free(Instance *inst)
{
    if (!inst) return;
    free(inst->name);
    free(inst);
}

int layer_in_mode(Instance *inst, const char *fn, unsigned modes)
{
    if (!inst) return 0;
    if (!(inst->mode & modes)) {
        (void)FAIL(inst, "%s must not be called in the current state (mode %u)", fn,
             (unsigned)inst->mode);
        return 0;
    }
    layer_log(inst, ST_OK, "logCalls", "%s", fn);
    return 1;
}

int layer_set_debug_logging(Instance *inst, int on, size_t n,
                            const char *const categories[])
{
    size_t i, j;
    for (i = 0; i < n; i++) {
        int known = 0;
        for (j = 0; j < N_CATEGORIES; j++)
            if (categories[i] && strcmp(categories[i], CATEGORIES[j]) == 0)
                known = 1;
        if (!known)
            return FAIL(inst, "setDebugLogging: unknown log category %s",
                        categories[i] ? categories[i] : "(null)");
    }
    inst->logging = on;
    return ST_OK;
}

int layer_enter_init(Instance *inst, double start_time)
{
    if (!layer_in_mode(inst, "enterInitializationMode", MODE_INSTANTIATED))
        return ST_ERROR;
    if (!isfinite(start_time))
        return FAIL(inst, "enterInitializationMode: startTime must be finite");
    inst->time = start_time;
    inst->mode = MODE_INIT;
    return ST_OK;
}

int layer_exit_init(Instance *inst)
{
    char message[256];
    if (!layer_in_mode(inst, "exitInitializationMode", MODE_INIT))
        return ST_ERROR;
    if (model_check(inst->v, message, sizeof(message)))
        return FAIL(inst, "exitInitializationMode: %s", message);
    inst->mode = (inst->iface == IFACE_ME || inst->cs_event_mode) ? MODE_EVENT
                                                                  : MODE_STEP;
    return ST_OK;
}

int layer_enter_event_mode(Instance *inst)
{
    if (!layer_in_mode(inst, "enterEventMode",
                       MODE_EVENT | MODE_CONTINUOUS | MODE_STEP))
        return ST_ERROR;
    inst->mode = MODE_EVENT;
    return ST_OK;
}

int layer_enter_continuous_mode(Instance *inst)
{
    if (!layer_in_mode(inst, "enterContinuousTimeMode", MODE_EVENT))
        return ST_ERROR;
    inst->mode = MODE_CONTINUOUS;
    return ST_OK;
}

int layer_terminate(Instance *inst)
{
    if (!layer_in_mode(inst, "terminate",
                       MODE_EVENT | MODE_CONTINUOUS | MODE_STEP))
        return ST_ERROR;
    inst->mode = MODE_TERMINATED;
    return ST_OK;
}

int layer_reset(Instance *inst)
{
    if (!layer_in_mode(inst, "reset", MODE_ANY)) return ST_ERROR;
    model_defaults(inst->v);
    inst->time = 0.0;
    inst->mode = MODE_INSTANTIATED;
    return ST_OK;
}

int layer_get(Instance *inst, const unsigned vr[], size_t n, double values[])
{
    double dx[MODEL_NX];
    int have_dx = 0;
    size_t i;
    if (!layer_in_mode(inst, "get", MODE_ANY)) return ST_ERROR;
    if (n > 0 && (!vr || !values))
        return FAIL(inst, "get: NULL value reference or value array");
    for (i = 0; i < n; i++) {
        switch (model_kind(vr[i])) {
        case KIND_INVALID:
            return FAIL(inst, "get: unknown value reference %u", vr[i]);
        case KIND_TIME:
            values[i] = inst->time;
            break;
        case KIND_DERIVATIVE:
            if (!have_dx) {
                model_derivatives(inst->time, inst->v, dx);
                have_dx = 1;
            }
            values[i] = dx[vr[i] - MODEL_DER_VR0];
            break;
        default:
            values[i] = inst->v[vr[i]];
        }
    }
    return ST_OK;
}

int layer_set(Instance *inst, const unsigned vr[], size_t n,
              const double values[])
{
    size_t i;
    if (!layer_in_mode(inst, "set", MODE_ANY & ~MODE_TERMINATED))
        return ST_ERROR;
    if (n > 0 && (!vr || !values))
        return FAIL(inst, "set: NULL value reference or value array");
    for (i = 0; i < n; i++) {
        const VarKind kind = model_kind(vr[i]);
        const int before_end_of_init =
            (inst->mode & (MODE_INSTANTIATED | MODE_INIT)) != 0;
        if (kind == KIND_INVALID)
            return FAIL(inst, "set: unknown value reference %u", vr[i]);
        if (kind == KIND_TIME || kind == KIND_DERIVATIVE)
            return FAIL(inst, "set: variable with value reference %u is "
                        "computed and cannot be set", vr[i]);
        if ((kind == KIND_PARAMETER || kind == KIND_STATE) && !before_end_of_init)
            return FAIL(inst, "set: value reference %u is a fixed parameter or "
                        "start value; set it before exitInitializationMode",
                        vr[i]);
        if (!isfinite(values[i]))
            return FAIL(inst, "set: value %g for value reference %u is not "
                        "finite", values[i], vr[i]);
    }
    for (i = 0; i < n; i++) inst->v[vr[i]] = values[i];
    return ST_OK;
}

int layer_set_time(Instance *inst, double t)
{
    if (!layer_in_mode(inst, "setTime", MODE_EVENT | MODE_CONTINUOUS))
        return ST_ERROR;
    if (!isfinite(t)) return FAIL(inst, "setTime: time %g is not finite", t);
    inst->time = t;
    return ST_OK;
}

static int check_nx(Instance *inst, const char *fn, const void *p, size_t n)
{
    if (n != MODEL_NX || !p)
        return FAIL(inst, "%s: expected %d continuous states, got %lu", fn,
                    MODEL_NX, (unsigned long)n);
    return ST_OK;
}

int layer_set_states(Instance *inst, const double x[], size_t n)
{
    size_t i;
    if (!layer_in_mode(inst, "setContinuousStates", MODE_CONTINUOUS | MODE_EVENT))
        return ST_ERROR;
    if (check_nx(inst, "setContinuousStates", x, n)) return ST_ERROR;
    for (i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return FAIL(inst, "setContinuousStates: state %lu = %g is not finite",
                        (unsigned long)i, x[i]);
    memcpy(inst->v + MODEL_STATE_VR0, x, n * sizeof(double));
    return ST_OK;
}

int layer_get_states(Instance *inst, double x[], size_t n)
{
    if (!layer_in_mode(inst, "getContinuousStates", MODE_ANY)) return ST_ERROR;
    if (check_nx(inst, "getContinuousStates", x, n)) return ST_ERROR;
    memcpy(x, inst->v + MODEL_STATE_VR0, n * sizeof(double));
    return ST_OK;
}

int layer_get_derivatives(Instance *inst, double dx[], size_t n)
{
    if (!layer_in_mode(inst, "getDerivatives", MODE_ANY)) return ST_ERROR;
    if (check_nx(inst, "getDerivatives", dx, n)) return ST_ERROR;
    model_derivatives(inst->time, inst->v, dx);
    return ST_OK;
}

int layer_get_nominals(Instance *inst, double x[], size_t n)
{
    size_t i;
    if (!layer_in_mode(inst, "getNominalsOfContinuousStates", MODE_ANY))
        return ST_ERROR;
    if (check_nx(inst, "getNominalsOfContinuousStates", x, n)) return ST_ERROR;
    for (i = 0; i < n; i++) x[i] = 1.0;
    return ST_OK;
}

int layer_do_step(Instance *inst, double t, double h)
{
    /* Importers accumulate t = t0 + k h in different ways; accept rounding. */
    const double slack = 1e-9 * (fabs(t) > 1.0 ? fabs(t) : 1.0);
    if (!layer_in_mode(inst, "doStep", MODE_STEP)) return ST_ERROR;
    if (!(h > 0.0) || !isfinite(h))
        return FAIL(inst, "doStep: communicationStepSize = %g must be > 0", h);
    if (!(fabs(t - inst->time) <= slack))
        return FAIL(inst, "doStep: currentCommunicationPoint = %.17g but the "
                    "FMU is at time %.17g", t, inst->time);
    model_step(t, h, inst->v);
    inst->time = t + h;
    return ST_OK;
}

int layer_get_state(Instance *inst, void **state)
{
    InstanceState *s;
    if (!layer_in_mode(inst, "getFMUState", MODE_ANY)) return ST_ERROR;
    if (!state) return FAIL(inst, "getFMUState: NULL state pointer");
    s = (InstanceState *)*state;
    if (!s) {
        s = (InstanceState *)malloc(sizeof(InstanceState));
        if (!s) return FAIL(inst, "getFMUState: out of memory");
        *state = s;
    }
    s->mode = inst->mode;
    s->time = inst->time;
    memcpy(s->v, inst->v, sizeof(inst->v));
    return ST_OK;
}

int layer_set_state(Instance *inst, const void *state)
{
    const InstanceState *s = (const InstanceState *)state;
    if (!layer_in_mode(inst, "setFMUState", MODE_ANY)) return ST_ERROR;
    if (!s) return FAIL(inst, "setFMUState: NULL state");
    inst->mode = s->mode;
    inst->time = s->time;
    memcpy(inst->v, s->v, sizeof(inst->v));
    return ST_OK;
}

int layer_free_state(Instance *inst, void **state)
{
    if (!state) return ST_OK;
    free(*state);
    *state = NULL;
    (void)inst;
    return ST_OK;
}
