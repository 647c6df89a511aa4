/*
 * model.c - outputs that are known functions of inputs of every FMI type:
 *   Float64, Float32:       out = gain * in
 *   Int8 ... UInt64:        out = in + offset
 *   Boolean:                out = flip ? !in : in
 *   Enumeration:            out = in
 *   vec[3] (Float64):       out[i] = gain * in[i]
 *   ivec[2] (Int32):        out[j] = in[j] + offset
 *   total (Float64):        sum of the integer, Boolean and Enumeration
 *                           inputs and ivec
 * No states.  The FMI 2 description exposes the subset FMI 2 has.
 */
#include <math.h>
#include <stdio.h>
#include "model.h"

static const VarType IN_TYPES[] = {
    TYPE_FLOAT64, TYPE_FLOAT32, TYPE_INT8, TYPE_UINT8, TYPE_INT16,
    TYPE_UINT16, TYPE_INT32, TYPE_UINT32, TYPE_INT64, TYPE_UINT64,
    TYPE_BOOLEAN, TYPE_ENUMERATION, TYPE_FLOAT64, TYPE_FLOAT64, TYPE_FLOAT64,
    TYPE_INT32, TYPE_INT32
};
#define N_IN (sizeof(IN_TYPES) / sizeof(IN_TYPES[0]))

/* the slot of a variable (array elements other than the first are not
 * value references of their own) */
static int is_variable(unsigned vr, unsigned base)
{
    const unsigned i = vr - base;
    return i <= 12 || i == 15;
}

VarKind model_kind(unsigned vr)
{
    if (vr == VR_TIME) return KIND_TIME;
    if (vr >= VR_IN0 && vr < VR_IN0 + N_IN && is_variable(vr, VR_IN0))
        return vr < VR_IN0 + 2 || vr == VR_IN_VEC ? KIND_INPUT
                                                  : KIND_DISCRETE_INPUT;
    if (vr >= VR_OUT0 && vr < VR_OUT0 + N_IN && is_variable(vr, VR_OUT0))
        return KIND_OUTPUT;
    if (vr == VR_TOTAL) return KIND_OUTPUT;
    if (vr == VR_GAIN || vr == VR_OFFSET || vr == VR_FLIP)
        return KIND_PARAMETER;
    return KIND_INVALID;
}

VarType model_type(unsigned vr)
{
    if (vr >= VR_IN0 && vr < VR_IN0 + N_IN) return IN_TYPES[vr - VR_IN0];
    if (vr >= VR_OUT0 && vr < VR_OUT0 + N_IN) return IN_TYPES[vr - VR_OUT0];
    if (vr == VR_OFFSET) return TYPE_INT32;
    if (vr == VR_FLIP) return TYPE_BOOLEAN;
    return TYPE_FLOAT64;
}

size_t model_size(unsigned vr)
{
    if (vr == VR_IN_VEC || vr == VR_IN_VEC + 20) return 3;
    if (vr == VR_IN_IVEC || vr == VR_IN_IVEC + 20) return 2;
    return 1;
}

void model_defaults(double *v)
{
    int i;
    for (i = 0; i < MODEL_NVR; i++) v[i] = 0.0;
    v[VR_IN_MODE] = 1.0;
    v[VR_GAIN] = 2.0;
    v[VR_OFFSET] = 1.0;
    v[VR_FLIP] = 1.0;
}

int model_check(const double *v, char *message, size_t size)
{
    if (!isfinite(v[VR_GAIN])) {
        snprintf(message, size, "gain = %g must be finite", v[VR_GAIN]);
        return 1;
    }
    return 0;
}

void model_compute(double t, double *v)
{
    unsigned i;
    double total = 0.0;
    (void)t;
    for (i = 0; i < N_IN; i++) {
        const VarType type = IN_TYPES[i];
        const double in = v[VR_IN0 + i];
        double out;
        if (type == TYPE_FLOAT64 || type == TYPE_FLOAT32)
            out = v[VR_GAIN] * in;
        else if (type == TYPE_BOOLEAN)
            out = (v[VR_FLIP] != 0.0) ? (in == 0.0) : (in != 0.0);
        else if (type == TYPE_ENUMERATION)
            out = in;
        else
            out = in + v[VR_OFFSET];
        if (type != TYPE_FLOAT64 && type != TYPE_FLOAT32) total += in;
        v[VR_OUT0 + i] = out;
    }
    v[VR_TOTAL] = total;
}

void model_derivatives(double t, const double *v, double *dx)
{
    (void)t; (void)v; (void)dx;
}

void model_event_indicators(double t, const double *v, double *z)
{
    (void)t; (void)v; (void)z;
}

void model_event_update(double t, double *v, EventResult *result)
{
    (void)t; (void)v;
    result->again = result->terminate = result->states_changed = 0;
    result->next_time = INFINITY;
}

int model_step_event(double t, const double *v) { (void)t; (void)v; return 0; }

int model_step(double t, double h, double *v)
{
    (void)t; (void)h; (void)v;   /* no states: outputs follow the inputs */
    return 0;
}
