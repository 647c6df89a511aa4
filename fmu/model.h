/*
 * model.h - the contract between a model file and the shared FMI layer.
 *
 * The layer (fmi_layer.c, fmi2_api.c, fmi3_api.c) knows nothing about the
 * equations.  It keeps every model variable in one flat array of doubles
 * indexed by value reference (an FMI 3 array variable takes the slots
 * vr .. vr + size - 1), converts to and from the FMI types at the API,
 * and calls the model_* functions below.  The model's own header (named
 * by MODEL_VARIABLES in config.h) gives MODEL_NVR (slots), MODEL_NX (continuous states, contiguous
 * from MODEL_STATE_VR0, derivatives from MODEL_DER_VR0) and MODEL_NZ (event
 * indicators).  config.h is generated at build time; it fixes
 * MODEL_VARIABLES, MODEL_IDENTIFIER and INSTANTIATION_TOKEN.
 */
#ifndef SMT_MODEL_H
#define SMT_MODEL_H

#include <stddef.h>
#include "config.h"

#ifndef MODEL_VARIABLES
#error "config.h must define MODEL_VARIABLES, the model's value-reference header"
#endif
#include MODEL_VARIABLES

#ifndef MODEL_NZ
#define MODEL_NZ 0
#endif

/* at least one element: C has no zero-length arrays */
#define MODEL_NX1 (MODEL_NX > 0 ? MODEL_NX : 1)
#define MODEL_NZ1 (MODEL_NZ > 0 ? MODEL_NZ : 1)

/* What a value reference is; the layer enforces when it may be set. */
typedef enum {
    KIND_INVALID = 0,
    KIND_TIME,
    KIND_PARAMETER,      /* fixed: settable before initialization ends */
    KIND_INPUT,          /* continuous input: settable at any time */
    KIND_DISCRETE_INPUT, /* settable in initialization, event mode (Model
                            Exchange) and step mode (Co-Simulation) only */
    KIND_STATE,          /* start value settable before initialization ends */
    KIND_DERIVATIVE,     /* computed, never settable */
    KIND_OUTPUT          /* computed by model_compute, never settable */
} VarKind;

/* The FMI type of a value reference (FMI 2: Real = FLOAT64, Integer =
 * INT32, Boolean, Enumeration). */
typedef enum {
    TYPE_FLOAT64 = 0, TYPE_FLOAT32, TYPE_INT8, TYPE_UINT8, TYPE_INT16,
    TYPE_UINT16, TYPE_INT32, TYPE_UINT32, TYPE_INT64, TYPE_UINT64,
    TYPE_BOOLEAN, TYPE_ENUMERATION
} VarType;

/* What an event (newDiscreteStates / updateDiscreteStates) decided. */
typedef struct {
    int again;           /* discrete states need another update */
    int terminate;       /* the simulation must end */
    int states_changed;  /* continuous states were re-initialized */
    double next_time;    /* next time event, or INFINITY for none */
} EventResult;

VarKind model_kind(unsigned vr);
VarType model_type(unsigned vr);
/* Number of slots of a variable (FMI 3 arrays); 1 for scalars. */
size_t model_size(unsigned vr);

/* Fill v[0..MODEL_NVR-1] with the start values. */
void model_defaults(double *v);

/* Check the parameters; on failure write a message and return nonzero. */
int model_check(const double *v, char *message, size_t size);

/* Update the KIND_OUTPUT slots of v from time, states and inputs. */
void model_compute(double t, double *v);

/* dx[0..MODEL_NX-1] = time derivative of the states at time t. */
void model_derivatives(double t, const double *v, double *dx);

/* Advance the states in v from t to t + h with the inputs held
 * (Co-Simulation); nonzero: the model ends the simulation at t + h. */
int model_step(double t, double h, double *v);

/* z[0..MODEL_NZ-1]: the event indicators (Model Exchange). */
void model_event_indicators(double t, const double *v, double *z);

/* An event at time t: update discrete variables and states in v. */
void model_event_update(double t, double *v, EventResult *result);

/* After an accepted integrator step: nonzero asks for event mode. */
int model_step_event(double t, const double *v);

#endif
