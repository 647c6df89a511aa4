/* model_variables.h - the value references of the model with every type.
 * Array variables take consecutive slots: vec 13..15, ivec 16..17 (and
 * their outputs 33..35, 36..37). */
#ifndef SMT_MODEL_VARIABLES_H
#define SMT_MODEL_VARIABLES_H

enum {
    VR_TIME = 0,
    /* inputs: Float64, Float32, the eight integer types, Boolean,
     * Enumeration, a Float64 array [3] and an Int32 array [2] */
    VR_IN0 = 1, VR_IN_BOOLEAN = 11, VR_IN_MODE = 12, VR_IN_VEC = 13,
    VR_IN_IVEC = 16,
    /* outputs, at the inputs' value reference + 20, and their sum */
    VR_OUT0 = 21, VR_TOTAL = 40,
    /* parameters: gain (Float64), offset (Int32), flip (Boolean) */
    VR_GAIN = 41, VR_OFFSET = 42, VR_FLIP = 43,
    MODEL_NVR = 44
};

#define MODEL_NX 0
#define MODEL_STATE_VR0 0
#define MODEL_DER_VR0 0
#define MODEL_NZ 0

#endif
