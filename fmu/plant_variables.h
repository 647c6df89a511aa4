/*
 * plant_variables.h - the value references of the point-mass plant
 * (dimension SMT_N, from config.h): what the shared layer sizes its
 * variable array and state vector by.  Every model file has its own.
 */
#ifndef SMT_PLANT_VARIABLES_H
#define SMT_PLANT_VARIABLES_H

#ifndef SMT_N
#error "config.h must define SMT_N (the plant dimension)"
#endif
#ifndef SMT_WALL
#define SMT_WALL 0                    /* no end stop */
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
    /* the end stop on axis 0 (only with SMT_WALL, see plant.c) */
    VR_WALL = VR_DER_V + SMT_N,       /* its position */
    VR_RESTITUTION = VR_WALL + 1,     /* rebound speed / impact speed */
    VR_REST_SPEED = VR_WALL + 2,      /* below it the mass stays at the wall */
    VR_GAP = VR_WALL + 3,             /* event indicator: wall - x[0] */
    VR_PUSH = VR_WALL + 4,            /* event indicator: force on the wall */
    VR_PINNED = VR_WALL + 5,          /* discrete state, not exposed */
    MODEL_NVR = SMT_WALL ? VR_WALL + 6 : VR_WALL
};

/* Continuous states are contiguous: x[0..N-1], v[0..N-1]; their
 * derivatives follow them in the same order. */
#define MODEL_NX (2 * SMT_N)
#define MODEL_STATE_VR0 VR_X
#define MODEL_DER_VR0 VR_DER_X

/* the end stop's two event indicators */
#define MODEL_NZ (SMT_WALL ? 2 : 0)

#endif
