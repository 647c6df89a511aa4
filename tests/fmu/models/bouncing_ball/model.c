/*
 * model.c - a ball falling under gravity onto the floor h = 0, which it
 * leaves with e times its impact speed (a state event: the indicator is
 * h), and on which it rests once that speed is below v_min.  Model
 * Exchange and Co-Simulation (an exact step).
 */
#include <math.h>
#include <stdio.h>
#include "model.h"

VarKind model_kind(unsigned vr)
{
    switch (vr) {
    case VR_TIME: return KIND_TIME;
    case VR_H: case VR_V: return KIND_STATE;
    case VR_DER_H: case VR_DER_V: return KIND_DERIVATIVE;
    case VR_G: case VR_E: case VR_V_MIN: return KIND_PARAMETER;
    case VR_BOUNCES: case VR_Z: return KIND_OUTPUT;
    default: return KIND_INVALID;
    }
}

VarType model_type(unsigned vr)
{
    return vr == VR_BOUNCES ? TYPE_INT32 : TYPE_FLOAT64;
}

size_t model_size(unsigned vr) { (void)vr; return 1; }

void model_defaults(double *v)
{
    int i;
    for (i = 0; i < MODEL_NVR; i++) v[i] = 0.0;
    v[VR_H] = 1.0;
    v[VR_G] = 9.81;
    v[VR_E] = 0.7;
    v[VR_V_MIN] = 0.5;
}

int model_check(const double *v, char *message, size_t size)
{
    if (!(v[VR_G] > 0.0 && v[VR_E] >= 0.0 && v[VR_E] < 1.0)) {
        snprintf(message, size, "g = %g must be > 0 and e = %g in [0, 1)",
                 v[VR_G], v[VR_E]);
        return 1;
    }
    return 0;
}

void model_compute(double t, double *v)
{
    (void)t;
    v[VR_Z] = v[VR_RESTING] != 0.0 ? 1.0 : v[VR_H];
}

void model_derivatives(double t, const double *v, double *dx)
{
    (void)t;
    dx[0] = v[VR_V];
    dx[1] = v[VR_RESTING] != 0.0 ? 0.0 : -v[VR_G];
}

void model_event_indicators(double t, const double *v, double *z)
{
    (void)t;
    z[0] = v[VR_RESTING] != 0.0 ? 1.0 : v[VR_H];
}

void model_event_update(double t, double *v, EventResult *result)
{
    (void)t;
    result->again = result->terminate = result->states_changed = 0;
    result->next_time = INFINITY;
    if (v[VR_RESTING] == 0.0 && v[VR_H] <= 0.0 && v[VR_V] < 0.0) {
        v[VR_H] = 0.0;
        v[VR_V] = -v[VR_E] * v[VR_V];
        v[VR_BOUNCES] += 1.0;
        if (v[VR_V] < v[VR_V_MIN]) {
            v[VR_V] = 0.0;
            v[VR_RESTING] = 1.0;
        }
        result->states_changed = 1;
    }
}

int model_step_event(double t, const double *v) { (void)t; (void)v; return 0; }

/* Co-Simulation: the flight is a parabola, so the step is exact, bounce
 * by bounce. */
int model_step(double t, double h, double *v)
{
    double left = h;
    (void)t;
    while (left > 0.0 && v[VR_RESTING] == 0.0) {
        const double g = v[VR_G], x = v[VR_H], u = v[VR_V];
        const double fall = (u + sqrt(u * u + 2.0 * g * x)) / g;
        if (fall > left) {
            v[VR_H] = x + u * left - 0.5 * g * left * left;
            v[VR_V] = u - g * left;
            break;
        }
        v[VR_H] = 0.0;
        v[VR_V] = -v[VR_E] * (u - g * fall);
        v[VR_BOUNCES] += 1.0;
        if (v[VR_V] < v[VR_V_MIN]) {
            v[VR_V] = 0.0;
            v[VR_RESTING] = 1.0;
        }
        left -= fall;
    }
    model_compute(t + h, v);
    return 0;
}
