/*
 * model.c - x' = k + r with k an Int32 discrete input (Model Exchange sets
 * it in event mode only) and r a continuous Float64 input.  The model
 * ends the simulation once x reaches x_stop: after an integrator step
 * (completedIntegratorStep asks for event mode, the event terminates), or
 * at the end of a Co-Simulation step.
 */
#include <math.h>
#include <stdio.h>
#include "model.h"

VarKind model_kind(unsigned vr)
{
    switch (vr) {
    case VR_TIME: return KIND_TIME;
    case VR_K: return KIND_DISCRETE_INPUT;
    case VR_R: return KIND_INPUT;
    case VR_X: return KIND_STATE;
    case VR_DER_X: return KIND_DERIVATIVE;
    case VR_X_STOP: return KIND_PARAMETER;
    default: return KIND_INVALID;
    }
}

VarType model_type(unsigned vr)
{
    return vr == VR_K ? TYPE_INT32 : TYPE_FLOAT64;
}

size_t model_size(unsigned vr) { (void)vr; return 1; }

void model_defaults(double *v)
{
    int i;
    for (i = 0; i < MODEL_NVR; i++) v[i] = 0.0;
    v[VR_K] = 1.0;
    v[VR_X_STOP] = 1e300;
}

int model_check(const double *v, char *message, size_t size)
{
    (void)v; (void)message; (void)size;
    return 0;
}

void model_compute(double t, double *v) { (void)t; (void)v; }

void model_derivatives(double t, const double *v, double *dx)
{
    (void)t;
    dx[0] = v[VR_K] + v[VR_R];
}

void model_event_indicators(double t, const double *v, double *z)
{
    (void)t; (void)v; (void)z;
}

void model_event_update(double t, double *v, EventResult *result)
{
    (void)t;
    result->again = result->states_changed = 0;
    result->terminate = v[VR_X] >= v[VR_X_STOP];
    result->next_time = INFINITY;
}

int model_step_event(double t, const double *v)
{
    (void)t;
    return v[VR_X] >= v[VR_X_STOP];
}

int model_step(double t, double h, double *v)
{
    (void)t;
    v[VR_X] += (v[VR_K] + v[VR_R]) * h;
    return v[VR_X] >= v[VR_X_STOP];
}
