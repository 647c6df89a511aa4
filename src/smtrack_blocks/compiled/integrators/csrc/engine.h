/* Internal declarations shared by the library's files (not its API).
 *
 * Every expression keeps the order of operations of the numba lane group
 * (lanes/adaptive_group.py), which repeats this library operation for
 * operation: a batch's lane rows equal single runs bit for bit only so.
 * The build turns off floating-point contraction for the same reason.
 */
#ifndef SMT_ENGINE_H
#define SMT_ENGINE_H

#include <math.h>
#include <stdint.h>

#include "smt.h"

/* The tolerance-relative excursion below which a relay of relative degree
 * two slides at order two, and the pull (two poles at -SLIDE_OMEGA) that
 * holds its signal there. */
#define SLIDE_OMEGA 20.0
#define SLIDE_K1 (2.0 * SLIDE_OMEGA)
#define SLIDE_K0 (SLIDE_OMEGA * SLIDE_OMEGA)
#define SLIDE_EXCURSION 10.0

enum { EVENT_CROSSING = 0, EVENT_SLIDE_START = 1, EVENT_SLIDE_END = 2,
       EVENT_FMU = 3, EVENT_FMU_JUMP = 4 };

/* What brought an FMU event: an indicator, a time event, a step, the
 * discrete inputs at the start. */
enum { FMU_STATE = 0, FMU_TIME = 1, FMU_STEP = 2, FMU_START = 3 };

/* Python's min and max of two floats (numba's): the first argument unless
 * the second compares below (above) it. */
static inline double py_min(double a, double b) { return b < a ? b : a; }
static inline double py_max(double a, double b) { return b > a ? b : a; }
static inline int64_t imax(int64_t a, int64_t b) { return b > a ? b : a; }

/* numpy's sign: +-1, and the argument itself for zero and NaN. */
static inline double np_sign(double x)
{
    if (x > 0.0) return 1.0;
    if (x < 0.0) return -1.0;
    return x;
}

/* One run's view of the diagram, its switches and its scratch. */
typedef struct run {
    const smt_model *m;
    double *pk;                 /* the packed parameters, mode slots set */
    int64_t nx, ni;             /* states; switches and indicators (>= 1) */
    /* the switches */
    double *mode, *sig, *band, *gs;
    uint8_t *slide;
    int64_t *rd;
    /* scratch of the switches' handling */
    double *Y, *U;
    double *W;                  /* 10 x nx */
    double *F;                  /* ni */
    double *B;                  /* ni x ni */
    double *r, *g0;             /* ni */
    int64_t *iw, *left;         /* ni */
    double *V;                  /* 6 x nx */
    /* the FMU event indicators' domains (+1: z > 0, -1: z <= 0) and the
     * next time event */
    double *zdom;
    double t_next;
    /* the event log */
    double *EV;
    int64_t ev_cap;
} run;

/* scratch.c */
int run_alloc_work(run *R);
void run_free_work(run *R);
int run_alloc_switches(run *R);
void run_free_switches(run *R);

/* dense.c */
void dense_prepare(int64_t method, const double *x, const double *xn,
                   const double *K, double h, double *Q, int64_t nx);
void dense_at(const double *x, const double *Q, double th, double *out,
              int64_t nx);
double rms(const double *v, int64_t n);

/* switches.c */
void set_mode(run *R, int64_t k, double value);
void signals(const run *R, const double *U, double *g);
int slide_rhs(run *R, double t, const double *x, double *dx);
int rhs(run *R, double t, const double *x, int64_t nslide, double *dx);
int sample(run *R, double t, const double *x, int64_t nslide, double *yo,
           double *ro, double *yb);
double margin(const run *R, const double *g, double hyst);
double indicator_margin(const run *R, const double *g);
int64_t start_modes(run *R, double t, const double *x, int64_t *nev);
int64_t apply_events(run *R, double t, const double *x, int64_t nslide,
                     int64_t *nev, double hyst, double excursion, int *ok);
double locate(run *R, double a, double b, double t, double h,
              const double *x, const double *Q, double *xd, int64_t nslide,
              double hyst);
double initial_step(run *R, double t, const double *x, const double *k0,
                    int64_t nslide, double rtol, double atol,
                    double max_step, double tend, double order, double *sc,
                    double *xs, double *err, double *k1);

#endif
