/*
 * fmi_layer.c - instance life cycle, mode checks, logging, variable access,
 * Model Exchange state access, the Co-Simulation step and FMU state copies.
 * Nothing here depends on the FMI version or on the equations.
 */
#include <ctype.h>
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

Instance *layer_new(const char *api, const char *name, Interface iface,
                    const char *token, EmitFn emit, void *env, AnyFn logger,
                    int logging)
{
    Instance *inst;
    Instance probe;            /* lets us log before anything is allocated */
    memset(&probe, 0, sizeof(probe));
    probe.name = (char *)(name ? name : "?");
    probe.emit = emit;
    probe.env = env;
    probe.logger = logger;
    probe.api = api;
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
    inst->api = api;
    model_defaults(inst->v);
    return inst;
}

void layer_free(Instance *inst)
{
    if (!inst) return;
    free(inst->name);
    free(inst);
}

/* The FMI name of a call: the API file's own ("fmi2GetReal"), or the
 * layer's short one with the API's prefix ("doStep" -> "fmi2DoStep"). */
static void api_name(const Instance *inst, const char *fn, char *out,
                     size_t size)
{
    if (strncmp(fn, "fmi", 3) == 0 || !inst->api)
        snprintf(out, size, "%s", fn);
    else
        snprintf(out, size, "%s%c%s", inst->api,
                 toupper((unsigned char)fn[0]), fn + 1);
}

int layer_in_mode(Instance *inst, const char *fn, unsigned modes)
{
    char name[96];
    if (!inst) return 0;
    if (!(inst->mode & modes)) {
        api_name(inst, fn, name, sizeof(name));
        (void)FAIL(inst, "%s must not be called in the current state (mode %u)",
                   name, (unsigned)inst->mode);
        return 0;
    }
    if (inst->logging) {     /* the name costs a format: only when logged */
        api_name(inst, fn, name, sizeof(name));
        layer_log(inst, ST_OK, "logCalls", "%s", name);
    }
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
    inst->terminated = 0;
    inst->mode = MODE_INSTANTIATED;
    return ST_OK;
}

static const char *const TYPE_NAMES[] = {
    "Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32",
    "UInt32", "Int64", "UInt64", "Boolean", "Enumeration"
};

double *layer_buffer(Instance *inst, const char *fn, size_t n)
{
    double *buffer = (double *)malloc((n > 0 ? n : 1) * sizeof(double));
    if (!buffer) (void)FAIL(inst, "%s: out of memory", fn);
    return buffer;
}

size_t layer_count(Instance *inst, const char *fn, const unsigned vr[],
                   size_t n)
{
    size_t i, total = 0;
    for (i = 0; i < n; i++) {
        if (model_kind(vr[i]) == KIND_INVALID) {
            (void)FAIL(inst, "%s: unknown value reference %u", fn, vr[i]);
            return (size_t)-1;
        }
        total += model_size(vr[i]);
    }
    return total;
}

/* The shared checks of get and set: references known, of a type the
 * function handles, and as many values as the variables hold. */
static int check_access(Instance *inst, const char *fn, unsigned types,
                        const unsigned vr[], size_t n, const void *values,
                        size_t nvalues)
{
    size_t i, total;
    if (n > 0 && (!vr || !values))
        return FAIL(inst, "%s: NULL value reference or value array", fn);
    total = layer_count(inst, fn, vr, n);
    if (total == (size_t)-1) return ST_ERROR;
    for (i = 0; i < n; i++) {
        const VarType type = model_type(vr[i]);
        if (!(types & TYPE_BIT(type)))
            return FAIL(inst, "%s: value reference %u is a %s variable", fn,
                        vr[i], TYPE_NAMES[type]);
    }
    if (total != nvalues)
        return FAIL(inst, "%s: %lu values given for variables holding %lu",
                    fn, (unsigned long)nvalues, (unsigned long)total);
    return ST_OK;
}

int layer_get(Instance *inst, const char *fn, unsigned types,
              const unsigned vr[], size_t n, double values[], size_t nvalues)
{
    double dx[MODEL_NX1];
    int have_dx = 0, computed = 0;
    size_t i, k, at = 0;
    if (!layer_in_mode(inst, fn, MODE_ANY)) return ST_ERROR;
    if (check_access(inst, fn, types, vr, n, values, nvalues)) return ST_ERROR;
    for (i = 0; i < n; i++) {
        const size_t size = model_size(vr[i]);
        switch (model_kind(vr[i])) {
        case KIND_TIME:
            values[at] = inst->time;
            break;
        case KIND_DERIVATIVE:
            if (!have_dx) {
                model_derivatives(inst->time, inst->v, dx);
                have_dx = 1;
            }
            values[at] = dx[vr[i] - MODEL_DER_VR0];
            break;
        case KIND_OUTPUT:
            if (!computed) {
                model_compute(inst->time, inst->v);
                computed = 1;
            }
            /* fall through */
        default:
            for (k = 0; k < size; k++) values[at + k] = inst->v[vr[i] + k];
        }
        at += size;
    }
    return ST_OK;
}

int layer_set(Instance *inst, const char *fn, unsigned types,
              const unsigned vr[], size_t n, const double values[],
              size_t nvalues)
{
    const int before_end_of_init =
        (inst && (inst->mode & (MODE_INSTANTIATED | MODE_INIT))) != 0;
    size_t i, k, at = 0;
    if (!layer_in_mode(inst, fn, MODE_ANY & ~MODE_TERMINATED))
        return ST_ERROR;
    if (check_access(inst, fn, types, vr, n, values, nvalues)) return ST_ERROR;
    for (i = 0; i < n; i++) {
        const VarKind kind = model_kind(vr[i]);
        const size_t size = model_size(vr[i]);
        if (kind == KIND_TIME || kind == KIND_DERIVATIVE || kind == KIND_OUTPUT)
            return FAIL(inst, "%s: variable with value reference %u is "
                        "computed and cannot be set", fn, vr[i]);
        if ((kind == KIND_PARAMETER || kind == KIND_STATE) && !before_end_of_init)
            return FAIL(inst, "%s: value reference %u is a fixed parameter or "
                        "start value; set it before exitInitializationMode",
                        fn, vr[i]);
        if (kind == KIND_DISCRETE_INPUT && inst->mode == MODE_CONTINUOUS)
            return FAIL(inst, "%s: value reference %u is a discrete input; "
                        "set it in event mode (enterEventMode first)", fn,
                        vr[i]);
        for (k = 0; k < size; k++)
            if (!isfinite(values[at + k]))
                return FAIL(inst, "%s: value %g for value reference %u is not "
                            "finite", fn, values[at + k], vr[i]);
        at += size;
    }
    at = 0;
    for (i = 0; i < n; i++) {
        const size_t size = model_size(vr[i]);
        for (k = 0; k < size; k++) inst->v[vr[i] + k] = values[at + k];
        at += size;
    }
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
    if (n != MODEL_NX || (n > 0 && !p))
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

int layer_get_event_indicators(Instance *inst, double z[], size_t n)
{
    if (!layer_in_mode(inst, "getEventIndicators", MODE_ANY)) return ST_ERROR;
    if (n != MODEL_NZ || (n > 0 && !z))
        return FAIL(inst, "getEventIndicators: expected %d event indicators, "
                    "got %lu", MODEL_NZ, (unsigned long)n);
    if (n > 0) model_event_indicators(inst->time, inst->v, z);
    return ST_OK;
}

int layer_event_update(Instance *inst, EventResult *result)
{
    if (!layer_in_mode(inst, "newDiscreteStates", MODE_EVENT)) return ST_ERROR;
    model_event_update(inst->time, inst->v, result);
    if (result->terminate)
        layer_log(inst, ST_OK, "logCalls", "the model ends the simulation "
                  "at t = %g", inst->time);
    return ST_OK;
}

int layer_completed_step(Instance *inst, int *enter_event_mode)
{
    if (!layer_in_mode(inst, "completedIntegratorStep", MODE_CONTINUOUS))
        return ST_ERROR;
    *enter_event_mode = model_step_event(inst->time, inst->v);
    return ST_OK;
}

int layer_do_step(Instance *inst, double t, double h, int *terminate)
{
    /* Importers accumulate t = t0 + k h in different ways; accept rounding. */
    const double slack = 1e-9 * (fabs(t) > 1.0 ? fabs(t) : 1.0);
    if (!layer_in_mode(inst, "doStep", MODE_STEP)) return ST_ERROR;
    if (!(h > 0.0) || !isfinite(h))
        return FAIL(inst, "doStep: communicationStepSize = %g must be > 0", h);
    if (!(fabs(t - inst->time) <= slack))
        return FAIL(inst, "doStep: currentCommunicationPoint = %.17g but the "
                    "FMU is at time %.17g", t, inst->time);
    *terminate = model_step(t, h, inst->v);
    inst->time = t + h;
    if (*terminate) {
        inst->terminated = 1;
        inst->mode = MODE_TERMINATED;
        layer_log(inst, ST_OK, "logCalls", "the model ends the simulation "
                  "at t = %g", inst->time);
    }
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
