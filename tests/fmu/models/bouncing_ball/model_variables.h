/* model_variables.h - the bouncing ball's value references. */
#ifndef SMT_MODEL_VARIABLES_H
#define SMT_MODEL_VARIABLES_H

enum {
    VR_TIME = 0,
    VR_H = 1,           /* height, state and output */
    VR_V = 2,           /* velocity, state and output */
    VR_DER_H = 3,
    VR_DER_V = 4,
    VR_G = 5,           /* gravity (parameter) */
    VR_E = 6,           /* coefficient of restitution (parameter) */
    VR_V_MIN = 7,       /* below this rebound speed the ball rests */
    VR_BOUNCES = 8,     /* Int32 output: bounces so far */
    VR_Z = 9,           /* the event indicator (FMI 3 lists it) */
    VR_RESTING = 10,    /* internal discrete state, not exposed */
    MODEL_NVR = 11
};

#define MODEL_NX 2
#define MODEL_STATE_VR0 VR_H
#define MODEL_DER_VR0 VR_DER_H
#define MODEL_NZ 1

#endif
