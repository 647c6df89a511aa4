/*
 * model.c - a staircase driven by time events: y steps up by `height` at
 * t = period, 2 period, ...; the state x integrates y.  No event
 * indicators: the FMU schedules every step as its next time event.
 */
#include <math.h>
#include <stdio.h>
#include "model.h"

VarKind model_kind(unsigned vr)
{
    switch (vr) {
    case VR_TIME: return KIND_TIME;
    case VR_PERIOD: case VR_HEIGHT: return KIND_PARAMETER;
    case VR_COUNT: case VR_Y: return KIND_OUTPUT;
    case VR_X: return KIND_STATE;
    case VR_DER_X: return KIND_DERIVATIVE;
    default: return KIND_INVALID;
    }
}

VarType model_type(unsigned vr)
{
    return vr == VR_COUNT ? TYPE_INT32 : TYPE_FLOAT64;
}

size_t model_size(unsigned vr) { (void)vr; return 1; }

void model_defaults(double *v)
{
    int i;
    for (i = 0; i < MODEL_NVR; i++) v[i] = 0.0;
    v[VR_PERIOD] = 0.5;
    v[VR_HEIGHT] = 1.0;
}

int model_check(const double *v, char *message, size_t size)
{
    if (!(v[VR_PERIOD] > 0.0 && isfinite(v[VR_HEIGHT]))) {
        snprintf(message, size, "period = %g must be > 0", v[VR_PERIOD]);
        return 1;
    }
    return 0;
}

void model_compute(double t, double *v) { (void)t; (void)v; }

void model_derivatives(double t, const double *v, double *dx)
{
    (void)t;
    dx[0] = v[VR_Y];
}

void model_event_indicators(double t, const double *v, double *z)
{
    (void)t; (void)v; (void)z;
}

void model_event_update(double t, double *v, EventResult *result)
{
    const double next = (v[VR_COUNT] + 1.0) * v[VR_PERIOD];
    result->again = result->terminate = result->states_changed = 0;
    /* at (or, by rounding, just before) the scheduled step */
    if (t >= next - 1e-12 * (1.0 + fabs(next))) {
        v[VR_COUNT] += 1.0;
        v[VR_Y] = v[VR_COUNT] * v[VR_HEIGHT];
    }
    result->next_time = (v[VR_COUNT] + 1.0) * v[VR_PERIOD];
}

int model_step_event(double t, const double *v) { (void)t; (void)v; return 0; }

/* Co-Simulation: x integrates the staircase exactly, stair by stair. */
int model_step(double t, double h, double *v)
{
    const double end = t + h;
    double now = t;
    for (;;) {
        const double next = (v[VR_COUNT] + 1.0) * v[VR_PERIOD];
        if (next > end + 1e-12 * (1.0 + fabs(end)))
            break;
        v[VR_X] += v[VR_Y] * (next - now);
        v[VR_COUNT] += 1.0;
        v[VR_Y] = v[VR_COUNT] * v[VR_HEIGHT];
        now = next;
    }
    if (end > now)
        v[VR_X] += v[VR_Y] * (end - now);
    return 0;
}
