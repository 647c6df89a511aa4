/*
 * fmi_layer.h - the FMI glue shared by FMI 2.0 and FMI 3.0, Model Exchange
 * and Co-Simulation.  fmi2_api.c and fmi3_api.c translate the standard's
 * calls into these functions; the model file supplies the equations
 * through model.h.  Status codes equal fmi2Status / fmi3Status.
 */
#ifndef SMT_FMI_LAYER_H
#define SMT_FMI_LAYER_H

#include <stddef.h>
#include "model.h"

enum { ST_OK = 0, ST_WARNING = 1, ST_DISCARD = 2, ST_ERROR = 3, ST_FATAL = 4 };

typedef enum { IFACE_ME, IFACE_CS } Interface;

typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INIT = 1 << 1,
    MODE_EVENT = 1 << 2,
    MODE_CONTINUOUS = 1 << 3,
    MODE_STEP = 1 << 4,
    MODE_TERMINATED = 1 << 5
} Mode;

#define MODE_ANY (MODE_INSTANTIATED | MODE_INIT | MODE_EVENT | MODE_CONTINUOUS \
                  | MODE_STEP | MODE_TERMINATED)

struct Instance;
/* Any function pointer (the importer's logger, cast back by the API file). */
typedef void (*AnyFn)(void);
/* Hands one formatted message to the importer's logger. */
typedef void (*EmitFn)(struct Instance *inst, int status, const char *category,
                       const char *message);

typedef struct Instance {
    char *name;
    Interface iface;
    Mode mode;
    double time;
    double v[MODEL_NVR];
    int logging;          /* debug messages on; errors are always logged */
    int cs_event_mode;    /* FMI 3 Co-Simulation with eventModeUsed */
    int terminated;       /* the model ended the simulation (doStep) */
    EmitFn emit;
    void *env;            /* importer's environment pointer */
    AnyFn logger;         /* importer's logger function */
    const char *api;      /* "fmi2" or "fmi3": the prefix of logged names */
} Instance;

typedef struct {
    Mode mode;
    double time;
    double v[MODEL_NVR];
} InstanceState;

Instance *layer_new(const char *api, const char *name, Interface iface,
                    const char *token, EmitFn emit, void *env, AnyFn logger,
                    int logging);
void layer_free(Instance *inst);
void layer_log(Instance *inst, int status, const char *category,
               const char *fmt, ...);
int layer_in_mode(Instance *inst, const char *fn, unsigned modes);

int layer_set_debug_logging(Instance *inst, int on, size_t n,
                            const char *const categories[]);
int layer_enter_init(Instance *inst, double start_time);
int layer_exit_init(Instance *inst);
int layer_enter_event_mode(Instance *inst);
int layer_enter_continuous_mode(Instance *inst);
int layer_terminate(Instance *inst);
int layer_reset(Instance *inst);

/* Variable access by FMI type: ``types`` is a bit mask of the VarTypes the
 * calling function may read or write (1 << TYPE_...); ``nvalues`` counts
 * array elements (FMI 3) and must equal the variables' total size. */
#define TYPE_BIT(t) (1u << (t))
int layer_get(Instance *inst, const char *fn, unsigned types,
              const unsigned vr[], size_t n, double values[], size_t nvalues);
int layer_set(Instance *inst, const char *fn, unsigned types,
              const unsigned vr[], size_t n, const double values[],
              size_t nvalues);
/* A scratch array of n doubles (at least one) for the API files' type
 * conversions, freed by the caller; NULL (logged) when out of memory. */
double *layer_buffer(Instance *inst, const char *fn, size_t n);
/* Total number of values of vr[0..n-1], or (size_t)-1 for an unknown
 * reference (logged). */
size_t layer_count(Instance *inst, const char *fn, const unsigned vr[],
                   size_t n);

int layer_set_time(Instance *inst, double t);
int layer_set_states(Instance *inst, const double x[], size_t n);
int layer_get_states(Instance *inst, double x[], size_t n);
int layer_get_derivatives(Instance *inst, double dx[], size_t n);
int layer_get_nominals(Instance *inst, double x[], size_t n);

int layer_get_event_indicators(Instance *inst, double z[], size_t n);
int layer_event_update(Instance *inst, EventResult *result);
int layer_completed_step(Instance *inst, int *enter_event_mode);

/* One Co-Simulation step; *terminate says the model ended the simulation
 * (the instance is then terminated: doStep is refused after it). */
int layer_do_step(Instance *inst, double t, double h, int *terminate);

int layer_get_state(Instance *inst, void **state);
int layer_set_state(Instance *inst, const void *state);
int layer_free_state(Instance *inst, void **state);

#endif
