/* The adaptive integrators of the compiled engine, built ahead of time.
 *
 * A diagram reaches them as three C functions of fixed signatures (numba
 * cfuncs generated per diagram, see codegen.py) inside an smt_model; the
 * library itself is compiled once, when the package is installed.
 *
 * Pointer arguments of the entry points that numba code calls (smt_run_row
 * and smt_lane_*) are declared intptr_t in smtrack_blocks' signatures of
 * them: an address taken with ndarray.ctypes.data.  On every 64-bit ABI the
 * package supports an integer and a pointer argument are passed alike.
 */
#ifndef SMT_H
#define SMT_H

#include <stdint.h>

#define SMT_ABI_VERSION 3

/* eval(t, x, p, Y, U, dx): every leaf output into Y, every leaf input into
 * U (the switches' signals among them) and the state derivative into dx. */
typedef void (*smt_eval)(double t, const double *x, const double *p,
                         double *Y, double *U, double *dx);
/* outputs(Y, yo): the diagram's outputs from the leaf outputs. */
typedef void (*smt_outputs)(const double *Y, double *yo);

/* event(what, t, x, p, Y, U, out): the FMU blocks' events at (t, x), x
 * written where an event re-initialises states.  what is one of
 * SMT_EVENT_*; out gets {handled (START: nothing; STEP: event mode
 * asked for; HANDLE: done), terminate, failed, next time event or
 * INFINITY}. */
typedef void (*smt_event)(int64_t what, double t, double *x,
                          const double *p, double *Y, double *U,
                          double *out);

enum { SMT_EVENT_START = 0, SMT_EVENT_STEP = 1, SMT_EVENT_HANDLE = 2 };

typedef struct smt_model {
    smt_eval eval_dx;          /* what a state derivative needs */
    smt_eval eval_all;         /* everything, for the recorded times */
    smt_outputs outputs;
    int64_t nx, ny, nu, no;    /* sizes of x, Y, U and yo */
    int64_t nind;              /* switches */
    const int64_t *rows;       /* nind: each switch's signal in U */
    const int64_t *slot_ptr;   /* nind + 1: the mode slots of switch k are */
    const int64_t *slot_idx;   /* slot_idx[slot_ptr[k] .. slot_ptr[k + 1]] */
    smt_event event;           /* NULL in a diagram without FMU events */
    int64_t nzi;               /* FMU event indicators */
    const int64_t *zrows;      /* nzi: each indicator's row in U */
} smt_model;

/* Where a run writes what it records (any pointer may be NULL where its
 * flag or size says it is unused). */
typedef struct smt_record {
    int64_t store;             /* states and outputs at every time */
    double *Xo;                /* nT x nx */
    double *Yo;                /* nT x ycols */
    int64_t ycols;
    double *So;                /* srows x scols: switch values */
    uint8_t *Lo;               /* srows x scols: sliding flags */
    double *Ro;                /* srows x ycols: relay ripple */
    int64_t srows, scols;
    int64_t metric;            /* feed the metric accumulator */
    double *acc;
    const int64_t *mi;
    const double *mf;
    double *EV;                /* ev_cap x 3: time, switch, kind */
    int64_t ev_cap;
} smt_record;

enum { SMT_DOPRI5 = 0, SMT_BS3 = 1 };

enum {
    SMT_FINISHED = 0,
    SMT_NOT_FINITE = 1,
    SMT_STEP_UNDERFLOW = 2,
    SMT_ZENO = 3,
    SMT_SINGULAR = 4,
    SMT_NO_MEMORY = 5,
    SMT_INTERRUPTED = 6,
    SMT_TERMINATED = 7,        /* an FMU ended the simulation */
    SMT_EVENT_FAILED = 8       /* an FMU's event call returned an error */
};

/* Set to 1 (from Python, on Ctrl-C) to stop every run at its next step;
 * the runs return SMT_INTERRUPTED.  The binding resets it. */
extern volatile int32_t smt_stop;

/* One run; info gets status, accepted and rejected steps, events and the
 * output times reached; with FMU events, then (as the bits of a double)
 * the time an FMU ended the run, and the FMU events handled.  Returns the
 * status. */
int64_t smt_integrate(const smt_model *m, int64_t method, const double *T,
                      int64_t nT, const double *x0, const double *params,
                      int64_t np, double rtol, double atol, double max_step,
                      const smt_record *rec, int64_t *info);

/* One run of a batch: metrics only, (optionally) states and outputs into
 * its rows; M gets the figures, ok whether it finished.  info has 8
 * entries (the first five as smt_integrate's); M has nfig. */
int64_t smt_run_row(const smt_model *m, int64_t method, const double *T,
                    int64_t nT, const double *x0, const double *params,
                    int64_t np, double rtol, double atol, double max_step, int64_t store,
                    double *XS, double *YS, int64_t ycols, const int64_t *mi,
                    const double *mf, int64_t nacc, int64_t nfig, double *M,
                    uint8_t *ok, int64_t *info);

/* Rows first..last-1 of a batch, one after the other (callers spread row
 * ranges over threads; the library holds no global state). */
void smt_run_rows(const smt_model *m, int64_t method, const double *T,
                  int64_t nT, const double *X0, const double *PP,
                  int64_t np, double rtol, double atol, double max_step, int64_t store,
                  double *XS, double *YS, int64_t ycols, const int64_t *mi,
                  const double *mf, int64_t nacc, int64_t nfig, double *M,
                  uint8_t *OK, int64_t *INFO, int64_t first, int64_t last);

/* The switches of one lane of a lane group: rows of its arrays. */
typedef struct smt_lane_switches {
    double *mode, *sig;
    uint8_t *slide;
    double *band, *gs;
    int64_t *rd;
} smt_lane_switches;

/* A lane's start, as smt_integrate starts: lock the switches, the field
 * k0 and the outputs yo at (t, x), the first step into *h.  Returns 1 if
 * the lane can stay in the lanes (no switch slides), 0 if it must run
 * alone; *nev gets the events logged. */
int64_t smt_lane_start(const smt_model *m, int64_t method, double t,
                       const double *x, double *pk,
                       const smt_lane_switches *sw, double rtol,
                       double atol, double max_step, double tend,
                       double *k0, double *yo, double *h, int64_t *nev);

/* A lane whose switch switched inside its step [t, tn] (fractions lo..hi
 * of h): locate the instant on the step's dense output q, decide the
 * switches there, and restart.  x becomes the state at the instant, k0 the
 * field there, *t_out the instant; counters = {events, repeats} and
 * *last the previous event's time (Zeno check).  Returns 1 if the lane
 * stays, 0 if it must run alone. */
int64_t smt_lane_event(const smt_model *m, double lo, double hi, double t,
                       double h, double tn, double *x, const double *q,
                       double *pk, const smt_lane_switches *sw, double hyst,
                       double excursion, int64_t *counters, double *last,
                       double *t_out, double *k0);

/* How far the nearest of nind switches is from switching, as the
 * integrators see it (the lane groups repeat it; negative once one has). */
double smt_margin(int64_t nind, const double *g, double *mode, double *sig,
                  uint8_t *slide, double *band, double hyst);

/* The metric accumulators (the same definitions as metrics.summary). */
void smt_metric_start(double *acc, int64_t nacc);
void smt_metric_add(double *acc, int64_t i, double t, const double *yo,
                    const double *ro, const uint8_t *slide,
                    const int64_t *mi, const double *mf);
void smt_metric_finish(const double *acc, const double *T, int64_t nT,
                       const int64_t *mi, double *out, int64_t nout,
                       int64_t ok);

int64_t smt_abi_version(void);

#endif
