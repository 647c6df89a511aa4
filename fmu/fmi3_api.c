/*
 * fmi3_api.c - the FMI 3.0 API (Model Exchange and Co-Simulation) over the
 * shared layer.  Every numeric type and Boolean is converted to and from
 * the layer's doubles here (arrays included: nValues counts their
 * elements); Enumerations are read and written through the Int64
 * functions.  String and Binary variables do not exist (zero-length
 * requests are accepted, anything else refused).  Scheduled Execution,
 * clocks and configuration mode are not provided.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "fmi_layer.h"

#define INST(c) ((Instance *)(c))

static void emit3(Instance *inst, int status, const char *category,
                  const char *message)
{
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)inst->logger;
    if (logger)
        logger((fmi3InstanceEnvironment)inst->env, (fmi3Status)status,
               category, message);
}

static fmi3Status refuse(fmi3Instance c, const char *fn)
{
    if (c)
        layer_log(INST(c), ST_ERROR, "logStatusError",
                  "%s is not supported by this FMU", fn);
    return fmi3Error;
}

static fmi3Status none_of_type(fmi3Instance c, const char *fn, size_t n)
{
    if (!c) return fmi3Error;
    if (n == 0) return fmi3OK;
    layer_log(INST(c), ST_ERROR, "logStatusError",
              "%s: this model has no variables of that type", fn);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn,
                               size_t nCategories,
                               const fmi3String categories[])
{
    if (!c) return fmi3Error;
    return (fmi3Status)layer_set_debug_logging(INST(c), loggingOn, nCategories,
                                               categories);
}

fmi3Instance fmi3InstantiateModelExchange(
    fmi3String instanceName, fmi3String instantiationToken,
    fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
    fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage)
{
    (void)resourcePath; (void)visible;
    return (fmi3Instance)layer_new("fmi3", instanceName, IFACE_ME, instantiationToken,
                                   emit3, instanceEnvironment,
                                   (AnyFn)logMessage, loggingOn);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken,
    fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
    fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables,
    fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage,
    fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance *inst;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    inst = layer_new("fmi3", instanceName, IFACE_CS, instantiationToken, emit3,
                     instanceEnvironment, (AnyFn)logMessage, loggingOn);
    if (inst) inst->cs_event_mode = eventModeUsed;
    return (fmi3Instance)inst;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken,
    fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
    fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption,
    fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath;
    (void)visible; (void)loggingOn; (void)clockUpdate; (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "Scheduled Execution is not supported by this FMU");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) { layer_free(INST(c)); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c,
                                       fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance,
                                       fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined,
                                       fmi3Float64 stopTime)
{
    (void)toleranceDefined; (void)tolerance;
    (void)stopTimeDefined; (void)stopTime;
    return c ? (fmi3Status)layer_enter_init(INST(c), startTime) : fmi3Error;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    return c ? (fmi3Status)layer_exit_init(INST(c)) : fmi3Error;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c)
{
    return c ? (fmi3Status)layer_enter_event_mode(INST(c)) : fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance c)
{
    return c ? (fmi3Status)layer_terminate(INST(c)) : fmi3Error;
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    return c ? (fmi3Status)layer_reset(INST(c)) : fmi3Error;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[],
                          size_t nvr, fmi3Float64 values[], size_t nValues)
{
    return c ? (fmi3Status)layer_get(INST(c), "fmi3GetFloat64",
                                     TYPE_BIT(TYPE_FLOAT64), vr, nvr, values,
                                     nValues)
             : fmi3Error;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[],
                          size_t nvr, const fmi3Float64 values[],
                          size_t nValues)
{
    return c ? (fmi3Status)layer_set(INST(c), "fmi3SetFloat64",
                                     TYPE_BIT(TYPE_FLOAT64), vr, nvr, values,
                                     nValues)
             : fmi3Error;
}

/* The other types go through a double buffer of the layer (every value of
 * these types up to 2^53 is exact in a double). */
#define TYPED(GET, SET, T, TYPES, FROM_DOUBLE) \
    fmi3Status GET(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                   T values[], size_t nValues) \
    { \
        double *buffer; \
        int status; \
        size_t i; \
        if (!c || !(buffer = layer_buffer(INST(c), #GET, nValues))) \
            return fmi3Error; \
        status = layer_get(INST(c), #GET, TYPES, vr, nvr, buffer, nValues); \
        if (status <= ST_WARNING) \
            for (i = 0; i < nValues; i++) values[i] = FROM_DOUBLE(buffer[i]); \
        free(buffer); \
        return (fmi3Status)status; \
    } \
    fmi3Status SET(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                   const T values[], size_t nValues) \
    { \
        double *buffer; \
        int status; \
        size_t i; \
        if (!c || !(buffer = layer_buffer(INST(c), #SET, nValues))) \
            return fmi3Error; \
        for (i = 0; i < nValues && values; i++) buffer[i] = (double)values[i]; \
        status = layer_set(INST(c), #SET, TYPES, vr, nvr, \
                           values ? buffer : NULL, nValues); \
        free(buffer); \
        return (fmi3Status)status; \
    }

#define AS(T) (T)
#define AS_BOOLEAN(x) ((x) != 0.0)

TYPED(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, TYPE_BIT(TYPE_FLOAT32),
      AS(fmi3Float32))
TYPED(fmi3GetInt8, fmi3SetInt8, fmi3Int8, TYPE_BIT(TYPE_INT8), AS(fmi3Int8))
TYPED(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, TYPE_BIT(TYPE_UINT8),
      AS(fmi3UInt8))
TYPED(fmi3GetInt16, fmi3SetInt16, fmi3Int16, TYPE_BIT(TYPE_INT16),
      AS(fmi3Int16))
TYPED(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, TYPE_BIT(TYPE_UINT16),
      AS(fmi3UInt16))
TYPED(fmi3GetInt32, fmi3SetInt32, fmi3Int32, TYPE_BIT(TYPE_INT32),
      AS(fmi3Int32))
TYPED(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32, TYPE_BIT(TYPE_UINT32),
      AS(fmi3UInt32))
TYPED(fmi3GetInt64, fmi3SetInt64, fmi3Int64,
      TYPE_BIT(TYPE_INT64) | TYPE_BIT(TYPE_ENUMERATION), AS(fmi3Int64))
TYPED(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, TYPE_BIT(TYPE_UINT64),
      AS(fmi3UInt64))
TYPED(fmi3GetBoolean, fmi3SetBoolean, fmi3Boolean, TYPE_BIT(TYPE_BOOLEAN),
      AS_BOOLEAN)

/* Strings do not exist in these models. */
#define NONE_GET(NAME, T) \
    fmi3Status NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                    T values[], size_t nValues) \
    { (void)vr; (void)values; (void)nValues; return none_of_type(c, #NAME, nvr); }
#define NONE_SET(NAME, T) \
    fmi3Status NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                    const T values[], size_t nValues) \
    { (void)vr; (void)values; (void)nValues; return none_of_type(c, #NAME, nvr); }

NONE_GET(fmi3GetString, fmi3String)
NONE_SET(fmi3SetString, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[],
                         size_t nvr, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return none_of_type(c, "fmi3GetBinary", nvr);
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[],
                         size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return none_of_type(c, "fmi3SetBinary", nvr);
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[],
                        size_t nvr, fmi3Clock values[])
{ (void)vr; (void)values; return none_of_type(c, "fmi3GetClock", nvr); }

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[],
                        size_t nvr, const fmi3Clock values[])
{ (void)vr; (void)values; return none_of_type(c, "fmi3SetClock", nvr); }

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c,
                                               fmi3ValueReference vr,
                                               size_t *n)
{ (void)vr; (void)n; return refuse(c, "fmi3GetNumberOfVariableDependencies"); }

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dep,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dep; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds;
    (void)nDependencies;
    return refuse(c, "fmi3GetVariableDependencies");
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s)
{
    return c ? (fmi3Status)layer_get_state(INST(c), s) : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s)
{
    return c ? (fmi3Status)layer_set_state(INST(c), s) : fmi3Error;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s)
{
    return c ? (fmi3Status)layer_free_state(INST(c), s) : fmi3Error;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s,
                                      size_t *size)
{ (void)s; (void)size; return refuse(c, "fmi3SerializedFMUStateSize"); }

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s,
                                 fmi3Byte bytes[], size_t size)
{ (void)s; (void)bytes; (void)size; return refuse(c, "fmi3SerializeFMUState"); }

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[],
                                   size_t size, fmi3FMUState *s)
{ (void)s; (void)bytes; (void)size; return refuse(c, "fmi3DeserializeFMUState"); }

fmi3Status fmi3GetDirectionalDerivative(
    fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
    const fmi3ValueReference knowns[], size_t nKnowns,
    const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
    size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns;
    (void)seed; (void)nSeed; (void)sensitivity; (void)nSensitivity;
    return refuse(c, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(
    fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
    const fmi3ValueReference knowns[], size_t nKnowns,
    const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
    size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns;
    (void)seed; (void)nSeed; (void)sensitivity; (void)nSensitivity;
    return refuse(c, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c)
{ return refuse(c, "fmi3EnterConfigurationMode"); }

fmi3Status fmi3ExitConfigurationMode(fmi3Instance c)
{ return refuse(c, "fmi3ExitConfigurationMode"); }

fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{ (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
  return refuse(c, "fmi3GetIntervalDecimal"); }

fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
  return refuse(c, "fmi3GetIntervalFraction"); }

fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[],
                               size_t nvr, fmi3Float64 shifts[])
{ (void)vr; (void)nvr; (void)shifts; return refuse(c, "fmi3GetShiftDecimal"); }

fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[],
                                size_t nvr, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return refuse(c, "fmi3GetShiftFraction"); }

fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[])
{ (void)vr; (void)nvr; (void)intervals;
  return refuse(c, "fmi3SetIntervalDecimal"); }

fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return refuse(c, "fmi3SetIntervalFraction"); }

fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[],
                               size_t nvr, const fmi3Float64 shifts[])
{ (void)vr; (void)nvr; (void)shifts; return refuse(c, "fmi3SetShiftDecimal"); }

fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[],
                                size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return refuse(c, "fmi3SetShiftFraction"); }

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c)
{
    /* no discrete states: nothing to evaluate */
    return layer_in_mode(INST(c), "fmi3EvaluateDiscreteStates", MODE_ANY)
               ? fmi3OK : fmi3Error;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c,
                                    fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    EventResult result;
    int status;
    if (!c) return fmi3Error;
    status = layer_event_update(INST(c), &result);
    if (status > ST_WARNING) return (fmi3Status)status;
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = result.again != 0;
    if (terminateSimulation) *terminateSimulation = result.terminate != 0;
    if (nominalsChanged) *nominalsChanged = fmi3False;
    if (valuesChanged) *valuesChanged = result.states_changed != 0;
    if (nextEventTimeDefined) *nextEventTimeDefined = isfinite(result.next_time);
    if (nextEventTime)
        *nextEventTime = isfinite(result.next_time) ? result.next_time : 0.0;
    return (fmi3Status)status;
}

/* ---- Model Exchange ---- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c)
{
    return c ? (fmi3Status)layer_enter_continuous_mode(INST(c)) : fmi3Error;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    int enter = 0, status;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c || !enterEventMode || !terminateSimulation) return fmi3Error;
    status = layer_completed_step(INST(c), &enter);
    *enterEventMode = enter != 0;
    *terminateSimulation = fmi3False;
    return (fmi3Status)status;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time)
{
    return c ? (fmi3Status)layer_set_time(INST(c), time) : fmi3Error;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[],
                                   size_t nx)
{
    return c ? (fmi3Status)layer_set_states(INST(c), x, nx) : fmi3Error;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c,
                                             fmi3Float64 derivatives[],
                                             size_t nx)
{
    return c ? (fmi3Status)layer_get_derivatives(INST(c), derivatives, nx)
             : fmi3Error;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 indicators[],
                                  size_t n)
{
    return c ? (fmi3Status)layer_get_event_indicators(INST(c), indicators, n)
             : fmi3Error;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx)
{
    return c ? (fmi3Status)layer_get_states(INST(c), x, nx) : fmi3Error;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c,
                                             fmi3Float64 nominals[], size_t nx)
{
    return c ? (fmi3Status)layer_get_nominals(INST(c), nominals, nx)
             : fmi3Error;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n)
{
    if (!c || !n) return fmi3Error;
    *n = MODEL_NZ;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n)
{
    if (!c || !n) return fmi3Error;
    *n = MODEL_NX;
    return fmi3OK;
}

/* ---- Co-Simulation ---- */

fmi3Status fmi3EnterStepMode(fmi3Instance c)
{
    if (!layer_in_mode(INST(c), "fmi3EnterStepMode", MODE_EVENT))
        return fmi3Error;
    INST(c)->mode = MODE_STEP;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c,
                                    const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return refuse(c, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    int status, terminate = 0;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi3Error;
    status = layer_do_step(INST(c), currentCommunicationPoint,
                           communicationStepSize, &terminate);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = terminate != 0;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = INST(c)->time;
    return (fmi3Status)status;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c,
                                      fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return refuse(c, "fmi3ActivateModelPartition");
}
