/* model_variables.h - the counter's value references. */
#ifndef SMT_MODEL_VARIABLES_H
#define SMT_MODEL_VARIABLES_H

enum {
    VR_TIME = 0,
    VR_K = 1,           /* Int32 discrete input: the slope */
    VR_R = 2,           /* Float64 continuous input, added to it */
    VR_X = 3,           /* state and output */
    VR_DER_X = 4,
    VR_X_STOP = 5,      /* parameter: the simulation ends when x reaches it */
    MODEL_NVR = 6
};

#define MODEL_NX 1
#define MODEL_STATE_VR0 VR_X
#define MODEL_DER_VR0 VR_DER_X
#define MODEL_NZ 0

#endif
