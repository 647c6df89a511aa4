/*
 * fmi2_api.c - the FMI 2.0 API (Model Exchange and Co-Simulation) over the
 * shared layer.  Real, Integer (and Enumeration) and Boolean variables are
 * converted to and from the layer's doubles here; String variables do not
 * exist (zero-length requests are accepted, anything else refused).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "fmi_layer.h"

#define INST(c) ((Instance *)(c))

static void emit2(Instance *inst, int status, const char *category,
                  const char *message)
{
    char escaped[1024];
    size_t i, j = 0;
    fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->logger;
    if (!logger) return;
    /* the FMI 2 logger takes a printf format: escape '%' */
    for (i = 0; message[i] && j + 2 < sizeof(escaped); i++) {
        if (message[i] == '%') escaped[j++] = '%';
        escaped[j++] = message[i];
    }
    escaped[j] = '\0';
    logger((fmi2ComponentEnvironment)inst->env, inst->name,
           (fmi2Status)status, category, escaped);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                               size_t nCategories,
                               const fmi2String categories[])
{
    if (!c) return fmi2Error;
    return (fmi2Status)layer_set_debug_logging(INST(c), loggingOn, nCategories,
                                               categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                              fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    return (fmi2Component)layer_new(
        "fmi2", instanceName, fmuType == fmi2ModelExchange ? IFACE_ME : IFACE_CS,
        fmuGUID, emit2, functions->componentEnvironment,
        (AnyFn)functions->logger, loggingOn);
}

void fmi2FreeInstance(fmi2Component c) { layer_free(INST(c)); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance;
    (void)stopTimeDefined; (void)stopTime;
    if (!layer_in_mode(INST(c), "fmi2SetupExperiment", MODE_INSTANTIATED))
        return fmi2Error;
    INST(c)->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    if (!c) return fmi2Error;
    return (fmi2Status)layer_enter_init(INST(c), INST(c)->time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return c ? (fmi2Status)layer_exit_init(INST(c)) : fmi2Error;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    return c ? (fmi2Status)layer_terminate(INST(c)) : fmi2Error;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    return c ? (fmi2Status)layer_reset(INST(c)) : fmi2Error;
}

#define REAL_TYPES TYPE_BIT(TYPE_FLOAT64)
#define INTEGER_TYPES (TYPE_BIT(TYPE_INT32) | TYPE_BIT(TYPE_ENUMERATION))
#define BOOLEAN_TYPES TYPE_BIT(TYPE_BOOLEAN)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[],
                       size_t nvr, fmi2Real value[])
{
    return c ? (fmi2Status)layer_get(INST(c), "fmi2GetReal", REAL_TYPES, vr,
                                     nvr, value, nvr)
             : fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[],
                       size_t nvr, const fmi2Real value[])
{
    return c ? (fmi2Status)layer_set(INST(c), "fmi2SetReal", REAL_TYPES, vr,
                                     nvr, value, nvr)
             : fmi2Error;
}

/* Integer (and Enumeration) and Boolean go through a double buffer of the
 * layer: a getter and a setter per type, converting each value. */
#define TYPED(GET, SET, T, TYPES, FROM_DOUBLE, TO_DOUBLE) \
    fmi2Status GET(fmi2Component c, const fmi2ValueReference vr[], \
                   size_t nvr, T value[]) \
    { \
        double *buffer; \
        int status; \
        size_t i; \
        if (!c || !(buffer = layer_buffer(INST(c), #GET, nvr))) \
            return fmi2Error; \
        status = layer_get(INST(c), #GET, TYPES, vr, nvr, buffer, nvr); \
        if (status <= ST_WARNING) \
            for (i = 0; i < nvr; i++) value[i] = FROM_DOUBLE(buffer[i]); \
        free(buffer); \
        return (fmi2Status)status; \
    } \
    fmi2Status SET(fmi2Component c, const fmi2ValueReference vr[], \
                   size_t nvr, const T value[]) \
    { \
        double *buffer; \
        int status; \
        size_t i; \
        if (!c || !(buffer = layer_buffer(INST(c), #SET, nvr))) \
            return fmi2Error; \
        for (i = 0; i < nvr && value; i++) buffer[i] = TO_DOUBLE(value[i]); \
        status = layer_set(INST(c), #SET, TYPES, vr, nvr, \
                           value ? buffer : NULL, nvr); \
        free(buffer); \
        return (fmi2Status)status; \
    }

#define AS_INTEGER(x) ((fmi2Integer)(x))
#define INTEGER_TO_DOUBLE(x) ((double)(x))
#define AS_BOOLEAN(x) ((x) != 0.0 ? fmi2True : fmi2False)
#define BOOLEAN_TO_DOUBLE(x) ((x) ? 1.0 : 0.0)

TYPED(fmi2GetInteger, fmi2SetInteger, fmi2Integer, INTEGER_TYPES, AS_INTEGER,
      INTEGER_TO_DOUBLE)
TYPED(fmi2GetBoolean, fmi2SetBoolean, fmi2Boolean, BOOLEAN_TYPES, AS_BOOLEAN,
      BOOLEAN_TO_DOUBLE)

static fmi2Status no_such(fmi2Component c, const char *fn, size_t nvr)
{
    if (!c) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    layer_log(INST(c), ST_ERROR, "logStatusError",
              "%s: this model has no variables of that type", fn);
    return fmi2Error;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[],
                         size_t nvr, fmi2String value[])
{ (void)vr; (void)value; return no_such(c, "fmi2GetString", nvr); }

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[],
                         size_t nvr, const fmi2String value[])
{ (void)vr; (void)value; return no_such(c, "fmi2SetString", nvr); }

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    return c ? (fmi2Status)layer_get_state(INST(c), FMUstate) : fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    return c ? (fmi2Status)layer_set_state(INST(c), FMUstate) : fmi2Error;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    return c ? (fmi2Status)layer_free_state(INST(c), FMUstate) : fmi2Error;
}

static fmi2Status unsupported(fmi2Component c, const char *fn)
{
    if (c)
        layer_log(INST(c), ST_ERROR, "logStatusError",
                  "%s is not supported by this FMU", fn);
    return fmi2Error;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s,
                                      size_t *size)
{ (void)s; (void)size; return unsupported(c, "fmi2SerializedFMUstateSize"); }

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s,
                                 fmi2Byte bytes[], size_t size)
{ (void)s; (void)bytes; (void)size; return unsupported(c, "fmi2SerializeFMUstate"); }

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[],
                                   size_t size, fmi2FMUstate *s)
{ (void)s; (void)bytes; (void)size; return unsupported(c, "fmi2DeSerializeFMUstate"); }

fmi2Status fmi2GetDirectionalDerivative(
    fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
    const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
    fmi2Real dvUnknown[])
{
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown;
    (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

/* ---- Model Exchange ---- */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    return c ? (fmi2Status)layer_enter_event_mode(INST(c)) : fmi2Error;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    EventResult result;
    int status;
    if (!c || !info) return fmi2Error;
    status = layer_event_update(INST(c), &result);
    if (status > ST_WARNING) return (fmi2Status)status;
    info->newDiscreteStatesNeeded = result.again ? fmi2True : fmi2False;
    info->terminateSimulation = result.terminate ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged =
        result.states_changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = isfinite(result.next_time) ? fmi2True
                                                            : fmi2False;
    info->nextEventTime = isfinite(result.next_time) ? result.next_time : 0.0;
    return (fmi2Status)status;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    return c ? (fmi2Status)layer_enter_continuous_mode(INST(c)) : fmi2Error;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    int enter = 0, status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c || !enterEventMode || !terminateSimulation) return fmi2Error;
    status = layer_completed_step(INST(c), &enter);
    *enterEventMode = enter ? fmi2True : fmi2False;
    *terminateSimulation = fmi2False;
    return (fmi2Status)status;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    return c ? (fmi2Status)layer_set_time(INST(c), time) : fmi2Error;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[],
                                   size_t nx)
{
    return c ? (fmi2Status)layer_set_states(INST(c), x, nx) : fmi2Error;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[],
                              size_t nx)
{
    return c ? (fmi2Status)layer_get_derivatives(INST(c), derivatives, nx)
             : fmi2Error;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[],
                                  size_t ni)
{
    return c ? (fmi2Status)layer_get_event_indicators(INST(c), eventIndicators,
                                                      ni)
             : fmi2Error;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    return c ? (fmi2Status)layer_get_states(INST(c), x, nx) : fmi2Error;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c,
                                             fmi2Real x_nominal[], size_t nx)
{
    return c ? (fmi2Status)layer_get_nominals(INST(c), x_nominal, nx)
             : fmi2Error;
}

/* ---- Co-Simulation ---- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c,
                                       const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c,
                                        const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    int terminate = 0, status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi2Error;
    status = layer_do_step(INST(c), currentCommunicationPoint,
                           communicationStepSize, &terminate);
    /* FMI 2 says "the simulation ends" as Discard, then
     * fmi2GetBooleanStatus(fmi2Terminated) is true */
    return terminate && status <= ST_WARNING ? fmi2Discard
                                             : (fmi2Status)status;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep");
}

static fmi2Status no_status(fmi2Component c, const char *fn)
{
    if (c)
        layer_log(INST(c), ST_ERROR, "logStatusError",
                  "%s: doStep never returns fmi2Pending, so there is no status",
                  fn);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s,
                         fmi2Status *value)
{ (void)s; (void)value; return no_status(c, "fmi2GetStatus"); }

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s,
                             fmi2Real *value)
{
    if (c && s == fmi2LastSuccessfulTime) {
        *value = INST(c)->time;
        return fmi2OK;
    }
    return no_status(c, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                fmi2Integer *value)
{ (void)s; (void)value; return no_status(c, "fmi2GetIntegerStatus"); }

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                fmi2Boolean *value)
{
    if (c && s == fmi2Terminated && value) {
        *value = INST(c)->terminated ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return no_status(c, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                               fmi2String *value)
{ (void)s; (void)value; return no_status(c, "fmi2GetStringStatus"); }
