/* What the numba lane groups leave to the library: a lane's start and its
 * events, with the scalar integrator's own functions, so that a lane's row
 * is the single run's. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"

static int lane_run(run *R, const smt_model *m, double *pk,
                    const smt_lane_switches *sw)
{
    memset(R, 0, sizeof *R);
    R->m = m;
    R->nx = m->nx;
    R->ni = imax(m->nind, 1);
    R->pk = pk;
    R->mode = sw->mode;
    R->sig = sw->sig;
    R->slide = sw->slide;
    R->band = sw->band;
    R->gs = sw->gs;
    R->rd = sw->rd;
    return run_alloc_work(R);
}

int64_t smt_lane_start(const smt_model *m, int64_t method, double t,
                       const double *x, double *pk,
                       const smt_lane_switches *sw, double rtol,
                       double atol, double max_step, double tend,
                       double *k0, double *yo, double *h, int64_t *nev)
{
    run R;
    if (!lane_run(&R, m, pk, sw))
        return 0;
    const int64_t nxa = imax(m->nx, 1), noa = imax(m->no, 1);
    double *mem = calloc((size_t)(4 * nxa + 2 * noa), sizeof(double));
    if (mem == NULL) {
        run_free_work(&R);
        return 0;
    }
    double *sc = mem, *xs = sc + nxa, *err = xs + nxa, *k1 = err + nxa,
           *ro = k1 + nxa, *yb = ro + noa;
    int64_t nslide = 0;
    *nev = 0;
    if (m->nind > 0)
        nslide = start_modes(&R, t, x, nev);
    int ok = rhs(&R, t, x, nslide, k0);
    sample(&R, t, x, nslide, yo, ro, yb);
    int64_t stays = nslide == 0 && ok;
    if (stays)
        *h = initial_step(&R, t, x, k0, nslide, rtol, atol, max_step, tend,
                          method == SMT_DOPRI5 ? 4.0 : 2.0, sc, xs, err, k1);
    free(mem);
    run_free_work(&R);
    return stays;
}

int64_t smt_lane_event(const smt_model *m, double lo, double hi, double t,
                       double h, double tn, double *x, const double *q,
                       double *pk, const smt_lane_switches *sw, double hyst,
                       double excursion, int64_t *counters, double *last,
                       double *t_out, double *k0)
{
    run R;
    if (!lane_run(&R, m, pk, sw))
        return 0;
    double *xd = malloc((size_t)imax(m->nx, 1) * sizeof(double));
    if (xd == NULL) {
        run_free_work(&R);
        return 0;
    }
    double th = locate(&R, lo, hi, t, h, x, q, xd, 0, hyst);
    double te = th < 1.0 ? t + th * h : tn;
    dense_at(x, q, th, xd, m->nx);
    memcpy(x, xd, (size_t)m->nx * sizeof(double));
    int ok;
    int64_t nslide = apply_events(&R, te, x, 0, &counters[0], hyst,
                                  excursion, &ok);
    if (te - *last <= 1e-9 * py_max(1.0, fabs(te))) {
        counters[1] += 1;
        if (counters[1] > 50)
            ok = 0;
    } else {
        counters[1] = 0;
    }
    *last = te;
    if (ok)
        ok = rhs(&R, te, x, nslide, k0);
    *t_out = te;
    free(xd);
    run_free_work(&R);
    return nslide == 0 && ok;
}

double smt_margin(int64_t nind, const double *g, double *mode, double *sig,
                  uint8_t *slide, double *band, double hyst)
{
    smt_model m;
    memset(&m, 0, sizeof m);
    m.nind = nind;
    run R;
    memset(&R, 0, sizeof R);
    R.m = &m;
    R.mode = mode;
    R.sig = sig;
    R.slide = slide;
    R.band = band;
    return margin(&R, g, hyst);
}
