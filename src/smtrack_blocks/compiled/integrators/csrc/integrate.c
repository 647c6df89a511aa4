/* The adaptive integration loop: embedded Runge-Kutta pairs with scipy's
 * step control, switches locked between located crossings. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"
#include "tableaus.h"

typedef struct tableau {
    const double *C, *A, *B, *E;
    int64_t lda;                /* row length of A */
    int64_t ns;                 /* stages, the last the new point (FSAL) */
    double expo, order;         /* step-size exponent, error order */
} tableau;

static tableau method_tableau(int64_t method)
{
    tableau tb;
    if (method == SMT_DOPRI5) {
        tb.C = C_DP; tb.A = &A_DP[0][0]; tb.B = B_DP; tb.E = E_DP;
        tb.lda = 5; tb.ns = 7; tb.expo = 5.0; tb.order = 4.0;
    } else {
        tb.C = C_BS; tb.A = &A_BS[0][0]; tb.B = B_BS; tb.E = E_BS;
        tb.lda = 2; tb.ns = 4; tb.expo = 3.0; tb.order = 2.0;
    }
    return tb;
}

/* scipy's select_initial_step, from the field k0 at (t, x); the last four
 * arguments are scratch. */
double initial_step(run *R, double t, const double *x, const double *k0,
                    int64_t nslide, double rtol, double atol,
                    double max_step, double tend, double order, double *sc,
                    double *xs, double *err, double *k1)
{
    const int64_t nx = R->nx;
    for (int64_t i = 0; i < nx; i++) {
        sc[i] = atol + fabs(x[i]) * rtol;
        xs[i] = x[i] / sc[i];
        err[i] = k0[i] / sc[i];
    }
    double d0 = rms(xs, nx);
    double d1 = rms(err, nx);
    double h0;
    if (d0 < 1e-5 || d1 < 1e-5)
        h0 = 1e-6;
    else
        h0 = 0.01 * d0 / d1;
    h0 = py_min(h0, tend - t);
    for (int64_t i = 0; i < nx; i++)
        xs[i] = x[i] + h0 * k0[i];
    rhs(R, t + h0, xs, nslide, k1);
    for (int64_t i = 0; i < nx; i++)
        err[i] = (k1[i] - k0[i]) / sc[i];
    double d2 = rms(err, nx) / h0;
    double h1;
    if (d1 <= 1e-15 && d2 <= 1e-15)
        h1 = py_max(1e-6, h0 * 1e-3);
    else
        h1 = pow(0.01 / py_max(d1, d2), 1.0 / (order + 1.0));
    return py_min(py_min(py_min(100.0 * h0, h1), tend - t), max_step);
}

static void record(const run *R, const smt_record *rec, int64_t ir, double t,
                   const double *xd, const double *yo, const double *ro,
                   int ripple)
{
    const smt_model *m = R->m;
    if (rec->store) {
        memcpy(rec->Xo + ir * R->nx, xd, (size_t)R->nx * sizeof(double));
        memcpy(rec->Yo + ir * rec->ycols, yo, (size_t)m->no * sizeof(double));
        if (rec->srows > 0) {
            if (ripple)         /* Ro comes zeroed: its pages left alone */
                memcpy(rec->Ro + ir * rec->ycols, ro,
                       (size_t)m->no * sizeof(double));
            for (int64_t k = 0; k < m->nind; k++) {
                rec->So[ir * rec->scols + k] = R->slide[k]
                    ? py_min(1.0, py_max(-1.0, R->sig[k])) : R->mode[k];
                rec->Lo[ir * rec->scols + k] = R->slide[k];
            }
        }
    }
    if (rec->metric)
        smt_metric_add(rec->acc, ir, t, yo, ro, R->slide, rec->mi, rec->mf);
}

/* An FMU event in the run's log: its cause as a negative switch number
 * (-1 - FMU_STATE, FMU_TIME, FMU_STEP or FMU_START), its kind
 * EVENT_FMU or EVENT_FMU_JUMP (states re-initialised). */
static int64_t log_fmu_event(run *R, int64_t n, double t, int64_t cause,
                             int jumped)
{
    if (n < R->ev_cap) {
        R->EV[n * 3 + 0] = t;
        R->EV[n * 3 + 1] = (double)(-1 - cause);
        R->EV[n * 3 + 2] = jumped ? EVENT_FMU_JUMP : EVENT_FMU;
    }
    return n + 1;
}

/* The FMU blocks' event call ``what`` at (t, x); the next time event is
 * read again.  *handled as the call's first answer; returns the run's
 * status. */
static int64_t fmu_event(run *R, int64_t what, double t, double *x,
                         int *handled)
{
    double out[4] = {0.0, 0.0, 0.0, INFINITY};
    R->m->event(what, t, x, R->pk, R->Y, R->U, out);
    *handled = out[0] != 0.0;
    R->t_next = out[3];
    if (out[2] != 0.0)
        return SMT_EVENT_FAILED;
    if (out[1] != 0.0)
        return SMT_TERMINATED;
    return SMT_FINISHED;
}

/* Each FMU event indicator's domain at (t, x).  One an event left at
 * zero (a ball on the floor) takes the side it heads for, from its
 * derivative along the field: then an excursion that leaves and comes
 * back within one step is still seen coming back. */
static void read_domains(run *R, double t, const double *x)
{
    const smt_model *m = R->m;
    const int64_t nx = R->nx;
    double *f = R->V, *xs = R->V + nx;
    m->eval_dx(t, x, R->pk, R->Y, R->U, f);
    int zero = 0;
    for (int64_t j = 0; j < m->nzi; j++) {
        double z = R->U[m->zrows[j]];
        R->zdom[j] = z > 0.0 ? 1.0 : -1.0;
        zero |= z == 0.0;
    }
    if (!zero)
        return;
    double xm = 1.0, fm = 1.0;
    for (int64_t i = 0; i < nx; i++) {
        xm = py_max(xm, fabs(x[i]));
        fm = py_max(fm, fabs(f[i]));
    }
    double e = 1e-7 * xm / fm;
    e = (t + e) - t;
    for (int64_t i = 0; i < nx; i++)
        xs[i] = x[i] + e * f[i];
    int64_t *at_zero = R->iw;
    for (int64_t j = 0; j < m->nzi; j++)
        at_zero[j] = R->U[m->zrows[j]] == 0.0;
    m->eval_dx(t + e, xs, R->pk, R->Y, R->U, R->V + 2 * nx);
    for (int64_t j = 0; j < m->nzi; j++)
        if (at_zero[j])
            R->zdom[j] = R->U[m->zrows[j]] > 0.0 ? 1.0 : -1.0;
}

/* An FMU event at (t, x): the FMUs' event iteration (x takes the states
 * they re-initialise), the indicators' domains, and the switches decided
 * again where the states jumped.  Returns the run's status. */
static int64_t fmu_handle(run *R, double t, double *x, int64_t cause,
                          int64_t *nslide, int64_t *nev, double hyst,
                          double excursion, int64_t *nfmu)
{
    int handled;
    double *before = R->W + 9 * R->nx;     /* a row slide_rhs leaves */
    memcpy(before, x, (size_t)R->nx * sizeof(double));
    int64_t status = fmu_event(R, SMT_EVENT_HANDLE, t, x, &handled);
    int jumped = memcmp(before, x, (size_t)R->nx * sizeof(double)) != 0;
    *nev = log_fmu_event(R, *nev, t, cause, jumped);
    *nfmu += 1;
    if (status != SMT_FINISHED)
        return status;
    read_domains(R, t, x);
    if (R->m->nind > 0) {
        int ok;
        *nslide = apply_events(R, t, x, *nslide, nev, hyst, excursion, &ok);
        if (!ok)
            return SMT_SINGULAR;
    }
    return SMT_FINISHED;
}

/* Whether events at t, after one at *last, have kept coming at one
 * instant (Zeno: switches that keep switching without sliding, or an FMU
 * that keeps scheduling events now). */
static int repeated_instant(double t, double *last, int64_t *repeats)
{
    if (t - *last <= 1e-9 * py_max(1.0, fabs(t)))
        *repeats += 1;
    else
        *repeats = 0;
    *last = t;
    return *repeats > 50;
}

/* The loop itself, on a run whose switches and scratch are allocated. */
static int64_t integrate(run *R, int64_t method, const double *T, int64_t nT,
                         const double *x0, double rtol, double atol,
                         double max_step, const smt_record *rec,
                         int64_t *info)
{
    const smt_model *m = R->m;
    const tableau tb = method_tableau(method);
    const int64_t nx = R->nx, nind = m->nind, ns = tb.ns, no = m->no;
    const int watched = nind > 0 || m->nzi > 0;   /* crossings to locate */
    const double tend = T[nT - 1];
    double t = T[0];
    int64_t status = SMT_FINISHED;
    /* one block for the vectors of the loop */
    const int64_t nxa = imax(nx, 1), noa = imax(no, 1), ni = R->ni;
    double *mem = calloc((size_t)(nxa * (6 + 7 + 4) + 3 * noa + 2 * ni),
                         sizeof(double));
    if (mem == NULL) {
        info[0] = SMT_NO_MEMORY;
        return SMT_NO_MEMORY;
    }
    double *x = mem, *xn = x + nxa, *xs = xn + nxa, *xd = xs + nxa,
           *sc = xd + nxa, *err = sc + nxa, *K = err + nxa,
           *Q = K + 7 * nxa, *yo = Q + 4 * nxa, *ro = yo + noa,
           *yb = ro + noa, *gend = yb + noa, *sigend = gend + ni;
    memcpy(x, x0, (size_t)nx * sizeof(double));
    double *W3 = R->V;          /* ws[9][0] */
    int ripple = 0;
    double xscale = 1.0;
    for (int64_t i = 0; i < nx; i++)
        xscale = py_max(xscale, fabs(x[i]));
    const double hyst = 1e-9 * xscale;
    const double excursion = SLIDE_EXCURSION * (atol + rtol * xscale);
    int64_t nev = 0, nsteps = 0, nrej = 0, nslide = 0, nfmu = 0;
    if (nind > 0)
        nslide = start_modes(R, t, x, &nev);
    if (m->event != NULL) {
        int asked;              /* discrete inputs other than at the start */
        status = fmu_event(R, SMT_EVENT_START, t, x, &asked);
        read_domains(R, t, x);
        if (status == SMT_FINISHED && asked)
            status = fmu_handle(R, t, x, FMU_START, &nslide, &nev, hyst,
                                excursion, &nfmu);
    }
    if (!rhs(R, t, x, nslide, K))
        status = SMT_SINGULAR;
    sample(R, t, x, nslide, yo, ro, yb);
    record(R, rec, 0, t, x, yo, ro, nslide > 0);
    int64_t ir = 1;
    double h_abs = initial_step(R, t, x, K, nslide, rtol, atol, max_step,
                                tend, tb.order, sc, xs, err, K + nx);
    double last_t = -INFINITY;
    int64_t repeats = 0;
    while (t < tend && status == SMT_FINISHED) {
        if (smt_stop) {
            status = SMT_INTERRUPTED;
            break;
        }
        if (R->t_next <= t) {          /* a time event due now */
            status = fmu_handle(R, t, x, FMU_TIME, &nslide, &nev, hyst,
                                excursion, &nfmu);
            if (repeated_instant(t, &last_t, &repeats))
                status = SMT_ZENO;
            if (status == SMT_FINISHED && !rhs(R, t, x, nslide, K))
                status = SMT_SINGULAR;
            continue;
        }
        double min_step = 10.0 * fabs(nextafter(t, INFINITY) - t);
        if (h_abs > max_step)
            h_abs = max_step;
        else if (h_abs < min_step)
            h_abs = min_step;
        int accepted = 0, rejected = 0, timed = 0;
        double t_new = t, h = 0.0;
        while (!accepted) {
            if (h_abs < min_step) {
                status = SMT_STEP_UNDERFLOW;
                break;
            }
            t_new = t + h_abs;
            if (t_new - tend > 0)
                t_new = tend;
            /* a step ends at the next time event (one at the end is not
             * one: the run stops there) */
            timed = R->t_next < tend && t_new >= R->t_next;
            if (timed)
                t_new = R->t_next;
            h = t_new - t;
            h_abs = fabs(h);
            /* the last stage is the new point itself (FSAL) */
            int solved = 1;
            for (int64_t s = 1; s < ns; s++) {
                double ts;
                if (s < ns - 1) {
                    for (int64_t i = 0; i < nx; i++) {
                        double dy = 0.0;
                        for (int64_t j = 0; j < s; j++)
                            dy += K[j * nx + i] * tb.A[s * tb.lda + j];
                        xs[i] = x[i] + dy * h;
                    }
                    ts = t + tb.C[s] * h;
                } else {
                    for (int64_t i = 0; i < nx; i++) {
                        double dy = 0.0;
                        for (int64_t j = 0; j < ns - 1; j++)
                            dy += K[j * nx + i] * tb.B[j];
                        xn[i] = x[i] + h * dy;
                        xs[i] = xn[i];
                    }
                    ts = t_new;
                }
                if (nslide == 0)
                    m->eval_dx(ts, xs, R->pk, R->Y, R->U, K + s * nx);
                else if (!slide_rhs(R, ts, xs, K + s * nx))
                    solved = 0;
            }
            if (!solved) {
                status = SMT_SINGULAR;
                break;
            }
            for (int64_t i = 0; i < nx; i++) {
                sc[i] = atol + py_max(fabs(x[i]), fabs(xn[i])) * rtol;
                double e = 0.0;
                for (int64_t j = 0; j < ns; j++)
                    e += K[j * nx + i] * tb.E[j];
                err[i] = e * h / sc[i];
            }
            double en = rms(err, nx);
            if (en != en) {
                status = SMT_NOT_FINITE;
                break;
            }
            if (en < 1.0) {
                double factor;
                if (en == 0.0)
                    factor = 10.0;
                else
                    factor = py_min(10.0, 0.9 * pow(en, -1.0 / tb.expo));
                if (rejected)
                    factor = py_min(1.0, factor);
                h_abs *= factor;
                accepted = 1;
            } else {
                h_abs *= py_max(0.2, 0.9 * pow(en, -1.0 / tb.expo));
                rejected = 1;
                nrej += 1;
            }
        }
        if (status != SMT_FINISHED)
            break;
        nsteps += 1;
        /* the signals at the end of the step come with its last stage */
        signals(R, R->U, gend);
        for (int64_t k = 0; k < nind; k++)
            sigend[k] = R->sig[k];
        double lo = 0.0, hi = -1.0;
        dense_prepare(method, x, xn, K, h, Q, nx);
        /* an output at a time event is the value after it */
        while (ir < nT && (T[ir] < t_new || (T[ir] == t_new && !timed))) {
            double th = (T[ir] - t) / h;
            dense_at(x, Q, th, xd, nx);
            if (nslide == 0) {
                m->eval_all(T[ir], xd, R->pk, R->Y, R->U, W3);
                m->outputs(R->Y, yo);
                if (ripple) {
                    for (int64_t i = 0; i < no; i++)
                        ro[i] = 0.0;
                    ripple = 0;
                }
            } else if (sample(R, T[ir], xd, nslide, yo, ro, yb)) {
                ripple = 1;
            } else {
                status = SMT_SINGULAR;
                break;
            }
            if (watched) {
                signals(R, R->U, R->gs);
                if (margin(R, R->gs, hyst) < 0.0) {
                    hi = th;
                    break;
                }
            }
            record(R, rec, ir, T[ir], xd, yo, ro, ripple);
            lo = th;
            ir += 1;
        }
        if (status != SMT_FINISHED)
            break;
        if (watched && hi < 0.0) {
            for (int64_t k = 0; k < nind; k++)
                R->sig[k] = sigend[k];
            if (margin(R, gend, hyst) < 0.0)
                hi = 1.0;
        }
        if (hi >= 0.0) {
            double th = locate(R, lo, hi, t, h, x, Q, xd, nslide, hyst);
            double t_ev = th < 1.0 ? t + th * h : t_new;
            dense_at(x, Q, th, xd, nx);
            t = t_ev;
            memcpy(x, xd, (size_t)nx * sizeof(double));
            int ok;
            nslide = apply_events(R, t, x, nslide, &nev, hyst, excursion,
                                  &ok);
            if (ok && m->event != NULL) {
                /* an FMU's indicator among them, or its time event */
                int due = timed && t == t_new;
                if (!due && m->nzi > 0) {
                    m->eval_dx(t, x, R->pk, R->Y, R->U, R->V);
                    signals(R, R->U, R->gs);
                    due = indicator_margin(R, R->gs) < 0.0;
                }
                if (due)
                    status = fmu_handle(R, t, x, m->nzi > 0 && !(timed
                                        && t == t_new) ? FMU_STATE : FMU_TIME,
                                        &nslide, &nev, hyst, excursion,
                                        &nfmu);
            }
            /* an instant where switches keep switching without sliding */
            if (repeated_instant(t, &last_t, &repeats))
                status = SMT_ZENO;
            if (status == SMT_FINISHED && (!ok || !rhs(R, t, x, nslide, K)))
                status = SMT_SINGULAR;
        } else {
            for (int64_t k = 0; k < nind; k++)
                if (R->band[k] > 0.0 && R->mode[k] * gend[k] > R->band[k])
                    R->band[k] = 0.0;
            t = t_new;
            memcpy(x, xn, (size_t)nx * sizeof(double));
            memcpy(K, K + (ns - 1) * nx, (size_t)nx * sizeof(double));
            if (m->event != NULL) {     /* a step event, a time event */
                int asked;
                status = fmu_event(R, SMT_EVENT_STEP, t, x, &asked);
                if (status == SMT_FINISHED && (asked || timed)) {
                    status = fmu_handle(R, t, x, asked ? FMU_STEP : FMU_TIME,
                                        &nslide, &nev, hyst, excursion,
                                        &nfmu);
                    last_t = t;
                    if (status == SMT_FINISHED && !rhs(R, t, x, nslide, K))
                        status = SMT_SINGULAR;
                }
            }
        }
        for (int64_t i = 0; i < nx; i++)
            if (!isfinite(x[i]))
                status = SMT_NOT_FINITE;
    }
    if (rec->store) {
        for (int64_t j = ir; j < nT; j++) {
            for (int64_t i = 0; i < nx; i++)
                rec->Xo[j * nx + i] = NAN;
            for (int64_t i = 0; i < rec->ycols; i++)
                rec->Yo[j * rec->ycols + i] = NAN;
        }
    }
    free(mem);
    info[0] = status;
    info[1] = nsteps;
    info[2] = nrej;
    info[3] = nev;
    info[4] = ir;
    if (m->event != NULL) {     /* (a batch's lanes keep theirs there) */
        if (status == SMT_TERMINATED)
            memcpy(&info[5], &t, sizeof t);
        info[6] = nfmu;
    }
    return status;
}

volatile int32_t smt_stop = 0;

int64_t smt_integrate(const smt_model *m, int64_t method, const double *T,
                      int64_t nT, const double *x0, const double *params,
                      int64_t np, double rtol, double atol, double max_step,
                      const smt_record *rec, int64_t *info)
{
    run R;
    memset(&R, 0, sizeof R);
    R.m = m;
    R.nx = m->nx;
    R.ni = imax(m->nind + m->nzi, 1);
    R.t_next = INFINITY;
    R.EV = rec->EV;
    R.ev_cap = rec->EV ? rec->ev_cap : 0;
    R.pk = malloc((size_t)imax(np, 1) * sizeof(double));
    R.zdom = malloc((size_t)imax(m->nzi, 1) * sizeof(double));
    int64_t status = SMT_NO_MEMORY;
    if (R.pk && R.zdom && run_alloc_switches(&R) && run_alloc_work(&R)) {
        if (np > 0)
            memcpy(R.pk, params, (size_t)np * sizeof(double));
        status = integrate(&R, method, T, nT, x0, rtol, atol, max_step,
                           rec, info);
    } else {
        info[0] = status;
    }
    run_free_work(&R);
    run_free_switches(&R);
    free(R.zdom);
    free(R.pk);
    return status;
}

int64_t smt_run_row(const smt_model *m, int64_t method, const double *T,
                    int64_t nT, const double *x0, const double *params,
                    int64_t np, double rtol, double atol, double max_step, int64_t store,
                    double *XS, double *YS, int64_t ycols, const int64_t *mi,
                    const double *mf, int64_t nacc, int64_t nfig, double *M,
                    uint8_t *ok, int64_t *info)
{
    double *acc = malloc((size_t)imax(nacc, 1) * sizeof(double));
    double EV[3];
    if (acc == NULL) {
        info[0] = SMT_NO_MEMORY;
        *ok = 0;
        return SMT_NO_MEMORY;
    }
    smt_metric_start(acc, nacc);
    smt_record rec;
    memset(&rec, 0, sizeof rec);
    rec.store = store;
    rec.Xo = XS;
    rec.Yo = YS;
    rec.ycols = ycols;
    rec.metric = 1;
    rec.acc = acc;
    rec.mi = mi;
    rec.mf = mf;
    rec.EV = EV;
    rec.ev_cap = 1;
    int64_t status = smt_integrate(m, method, T, nT, x0, params, np, rtol,
                                   atol, max_step, &rec, info);
    *ok = status == SMT_FINISHED;
    smt_metric_finish(acc, T, nT, mi, M, nfig, status == SMT_FINISHED);
    free(acc);
    return status;
}

void smt_run_rows(const smt_model *m, int64_t method, const double *T,
                  int64_t nT, const double *X0, const double *PP,
                  int64_t np, double rtol, double atol, double max_step, int64_t store,
                  double *XS, double *YS, int64_t ycols, const int64_t *mi,
                  const double *mf, int64_t nacc, int64_t nfig, double *M,
                  uint8_t *OK, int64_t *INFO, int64_t first, int64_t last)
{
    for (int64_t r = first; r < last; r++)
        smt_run_row(m, method, T, nT, X0 + r * m->nx, PP + r * np, np, rtol,
                    atol, max_step, store,
                    store ? XS + r * nT * m->nx : NULL,
                    store ? YS + r * nT * ycols : NULL, ycols, mi, mf, nacc,
                    nfig, M + r * nfig, OK + r, INFO + r * 8);
}

int64_t smt_abi_version(void)
{
    return SMT_ABI_VERSION;
}
