/* model_variables.h - the staircase's value references. */
#ifndef SMT_MODEL_VARIABLES_H
#define SMT_MODEL_VARIABLES_H

enum {
    VR_TIME = 0,
    VR_PERIOD = 1,      /* parameter: time between steps */
    VR_HEIGHT = 2,      /* parameter: height of a step */
    VR_COUNT = 3,       /* Int32 output: steps taken */
    VR_Y = 4,           /* Float64 output: count * height */
    VR_X = 5,           /* state and output: the integral of y */
    VR_DER_X = 6,
    MODEL_NVR = 7
};

#define MODEL_NX 1
#define MODEL_STATE_VR0 VR_X
#define MODEL_DER_VR0 VR_DER_X
#define MODEL_NZ 0

#endif
