/*
 * model.h - the contract between a model file and the shared FMI layer.
 *
 * The layer (fmi_layer.c, fmi2_api.c, fmi3_api.c) knows nothing about the
 * equations.  It keeps every model variable in one flat array of doubles
 * indexed by value reference, and calls the model_* functions below.
 * config.h is generated at export time; it fixes the dimension SMT_N,
 * MODEL_IDENTIFIER and INSTANTIATION_TOKEN.
 */
#ifndef SMT_MODEL_H
#define SMT_MODEL_H

#include <stddef.h>
#include "config.h"

#ifndef SMT_N
#error "config.h must define SMT_N (the plant dimension)"
#endif

/* Value references of the point-mass plant (dimension SMT_N). */
enum {
    VR_TIME = 0,                      /* independent variable (FMI 3 only) */
    VR_MASS = 1,
    VR_DAMPING = 2,
    VR_AMPLITUDE = 3,                 /* disturbance_amplitude[i] */
    VR_FREQUENCY = VR_AMPLITUDE + SMT_N,
    VR_PHASE = VR_FREQUENCY + SMT_N,
    VR_U = VR_PHASE + SMT_N,          /* inputs u[i] */
    VR_X = VR_U + SMT_N,              /* states/outputs x[i] */
    VR_V = VR_X + SMT_N,              /* states/outputs v[i] */
    VR_DER_X = VR_V + SMT_N,          /* der(x[i]) */
    VR_DER_V = VR_DER_X + SMT_N,      /* der(v[i]) */
    MODEL_NVR = VR_DER_V + SMT_N
};

/* Continuous states are contiguous: x[0..N-1], v[0..N-1]; their
 * derivatives follow them in the same order. */
#define MODEL_NX (2 * SMT_N)
#define MODEL_STATE_VR0 VR_X
#define MODEL_DER_VR0 VR_DER_X

/* What a value reference is; the layer enforces when it may be set. */
typedef enum {
    KIND_INVALID = 0,
    KIND_TIME,
    KIND_PARAMETER,    /* fixed: settable before initialization ends */
    KIND_INPUT,        /* settable at any time */
    KIND_STATE,        /* start value settable before initialization ends */
    KIND_DERIVATIVE    /* computed, never settable */
} VarKind;

VarKind model_kind(unsigned vr);

/* Fill v[0..MODEL_NVR-1] with the start values. */
void model_defaults(double *v);

/* Check the parameters; on failure write a message and return nonzero. */
int model_check(const double *v, char *message, size_t size);

/* dx[0..MODEL_NX-1] = time derivative of the states at time t. */
void model_derivatives(double t, const double *v, double *dx);

/* Advance the states in v from t to t + h with the inputs held: exact. */
void model_step(double t, double h, double *v);

#endif
