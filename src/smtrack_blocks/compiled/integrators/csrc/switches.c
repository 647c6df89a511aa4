/* The switches: locking, crossings, sliding (Filippov, Utkin's equivalent
 * value), and their location on a step's dense output.  The reasoning is
 * on the docs' internals page; the arithmetic is the lane group's. */
#include <math.h>
#include <stdlib.h>

#include "engine.h"

#define ROW(a, i) ((a) + (i) * R->nx)

void set_mode(run *R, int64_t k, double value)
{
    const smt_model *m = R->m;
    for (int64_t j = m->slot_ptr[k]; j < m->slot_ptr[k + 1]; j++)
        R->pk[m->slot_idx[j]] = value;
}

/* The switches' signals into g, the FMU event indicators after them. */
void signals(const run *R, const double *U, double *g)
{
    const smt_model *m = R->m;
    for (int64_t k = 0; k < m->nind; k++)
        g[k] = U[m->rows[k]];
    for (int64_t j = 0; j < m->nzi; j++)
        g[m->nind + j] = U[m->zrows[j]];
}

/* How far the nearest FMU event indicator (after the switches in g) is
 * from leaving its domain, z > 0 (+1) or z < 0 (-1).  Zero belongs to
 * both: an indicator an event left there heads for the side its domain
 * says (read_domains), and one that reaches zero on its way is seen past
 * it. */
double indicator_margin(const run *R, const double *g)
{
    double v = INFINITY;
    for (int64_t j = 0; j < R->m->nzi; j++) {
        double z = g[R->m->nind + j];
        v = py_min(v, R->zdom[j] > 0.0 ? z : -z);
    }
    return v;
}

/* Solve B[:n, :n] s = r[:n] in place, partial pivoting; 0 if singular. */
static int solve_small(double *B, double *r, int64_t n, int64_t ld)
{
    for (int64_t c = 0; c < n; c++) {
        int64_t piv = c;
        for (int64_t i = c + 1; i < n; i++)
            if (fabs(B[i * ld + c]) > fabs(B[piv * ld + c]))
                piv = i;
        if (!(fabs(B[piv * ld + c]) > 0.0))
            return 0;
        if (piv != c) {
            for (int64_t j = 0; j < n; j++) {
                double tmp = B[c * ld + j];
                B[c * ld + j] = B[piv * ld + j];
                B[piv * ld + j] = tmp;
            }
            double tmp = r[c];
            r[c] = r[piv];
            r[piv] = tmp;
        }
        for (int64_t i = c + 1; i < n; i++) {
            double f = B[i * ld + c] / B[c * ld + c];
            for (int64_t j = c; j < n; j++)
                B[i * ld + j] -= f * B[c * ld + j];
            r[i] -= f * r[c];
        }
    }
    for (int64_t c = n - 1; c >= 0; c--) {
        double s = r[c];
        for (int64_t j = c + 1; j < n; j++)
            s -= B[c * ld + j] * r[j];
        r[c] = s / B[c * ld + c];
    }
    return 1;
}

/* out = x + e v: the point of a directional difference. */
static void shift(const double *x, const double *v, double e, double *out,
                  int64_t nx)
{
    for (int64_t i = 0; i < nx; i++)
        out[i] = x[i] + e * v[i];
}

/* A difference step that moves x by about 1e-7 of its size along v. */
static double step_scale(const double *x, const double *v, int64_t nx)
{
    double xm = 1.0, vm = 0.0;
    for (int64_t i = 0; i < nx; i++) {
        xm = py_max(xm, fabs(x[i]));
        vm = py_max(vm, fabs(v[i]));
    }
    return 1e-7 * xm / py_max(vm, 1.0);
}

/* The field with the sliding switches at their equivalent values: at order
 * one they keep their signal's derivative at zero, at order two its second
 * derivative at -K1 g' - K0 g; both affine in the switch values, a + B s,
 * from directional differences.  sig gets the unclipped solution, the mode
 * slots the clipped one.  0 if B is singular. */
int slide_rhs(run *R, double t, const double *x, double *dx)
{
    const smt_model *m = R->m;
    const int64_t nx = R->nx, *rows = m->rows;
    double *Y = R->Y, *U = R->U, *W = R->W, *B = R->B, *r = R->r,
           *g0 = R->g0, *F = R->F;
    int64_t *iw = R->iw;
    const int64_t ld = R->ni;
    int64_t n = 0;
    int second = 0;
    for (int64_t k = 0; k < m->nind; k++) {
        if (R->slide[k]) {
            iw[n] = k;
            n += 1;
            set_mode(R, k, 0.0);
            if (R->rd[k] == 2)
                second = 1;
        }
    }
    /* the field at switch values 0 and the signals' derivatives along it */
    m->eval_dx(t, x, R->pk, Y, U, ROW(W, 0));
    for (int64_t q = 0; q < n; q++)
        g0[q] = U[rows[iw[q]]];
    double e = step_scale(x, ROW(W, 0), nx);
    e = (t + e) - t;
    shift(x, ROW(W, 0), e, ROW(W, 1), nx);
    m->eval_dx(t + e, ROW(W, 1), R->pk, Y, U, ROW(W, 2));
    for (int64_t q = 0; q < n; q++) {
        double gd = (U[rows[iw[q]]] - g0[q]) / e;
        if (R->rd[iw[q]] == 1)
            r[q] = -gd;
        else
            r[q] = -SLIDE_K1 * gd - SLIDE_K0 * g0[q];
    }
    if (second) {
        /* g'' = (curvature of g along (1, f)) + grad g . f', at values 0 */
        for (int64_t i = 0; i < nx; i++)
            ROW(W, 4)[i] = (ROW(W, 2)[i] - ROW(W, 0)[i]) / e;
        double e3 = 1e3 * step_scale(x, ROW(W, 0), nx);
        shift(x, ROW(W, 0), e3, ROW(W, 3), nx);
        m->eval_dx(t + e3, ROW(W, 3), R->pk, Y, U, ROW(W, 5));
        for (int64_t q = 0; q < n; q++)
            F[q] = U[rows[iw[q]]];
        shift(x, ROW(W, 0), -e3, ROW(W, 3), nx);
        m->eval_dx(t - e3, ROW(W, 3), R->pk, Y, U, ROW(W, 5));
        for (int64_t q = 0; q < n; q++)
            F[q] = (F[q] - 2.0 * g0[q] + U[rows[iw[q]]]) / (e3 * e3);
        double e2 = step_scale(x, ROW(W, 4), nx);
        shift(x, ROW(W, 4), e2, ROW(W, 3), nx);
        m->eval_dx(t, ROW(W, 3), R->pk, Y, U, ROW(W, 5));
        for (int64_t q = 0; q < n; q++)
            if (R->rd[iw[q]] == 2)
                r[q] -= F[q] + (U[rows[iw[q]]] - g0[q]) / e2;
    }
    for (int64_t j = 0; j < n; j++) {
        set_mode(R, iw[j], 1.0);
        m->eval_dx(t, x, R->pk, Y, U, ROW(W, 5));
        /* order 1: grad g . (f_j - f_0) */
        for (int64_t i = 0; i < nx; i++)
            ROW(W, 6)[i] = ROW(W, 5)[i] - ROW(W, 0)[i];
        double e1 = step_scale(x, ROW(W, 6), nx);
        shift(x, ROW(W, 6), e1, ROW(W, 3), nx);
        m->eval_dx(t, ROW(W, 3), R->pk, Y, U, ROW(W, 7));
        for (int64_t q = 0; q < n; q++)
            B[q * ld + j] = (U[rows[iw[q]]] - g0[q]) / e1;
        if (second) {
            /* order 2: grad g . (f_j' - f_0'), f' along the field itself */
            double ej = step_scale(x, ROW(W, 5), nx);
            ej = (t + ej) - t;
            shift(x, ROW(W, 5), ej, ROW(W, 3), nx);
            m->eval_dx(t + ej, ROW(W, 3), R->pk, Y, U, ROW(W, 7));
            for (int64_t i = 0; i < nx; i++)
                ROW(W, 8)[i] = (ROW(W, 7)[i] - ROW(W, 5)[i]) / ej
                               - ROW(W, 4)[i];
            double e2 = step_scale(x, ROW(W, 8), nx);
            shift(x, ROW(W, 8), e2, ROW(W, 3), nx);
            m->eval_dx(t, ROW(W, 3), R->pk, Y, U, ROW(W, 7));
            for (int64_t q = 0; q < n; q++)
                if (R->rd[iw[q]] == 2)
                    B[q * ld + j] = (U[rows[iw[q]]] - g0[q]) / e2;
        }
        set_mode(R, iw[j], 0.0);
    }
    int ok = solve_small(B, r, n, ld);
    for (int64_t j = 0; j < n; j++) {
        double v = ok ? r[j] : 0.0;
        R->sig[iw[j]] = v;
        set_mode(R, iw[j], py_min(1.0, py_max(-1.0, v)));
    }
    m->eval_dx(t, x, R->pk, Y, U, dx);
    return ok;
}

/* The field: the diagram's own, or the sliding one while switches slide.
 * U holds the inputs at (t, x) afterwards. */
int rhs(run *R, double t, const double *x, int64_t nslide, double *dx)
{
    if (nslide == 0) {
        R->m->eval_dx(t, x, R->pk, R->Y, R->U, dx);
        return 1;
    }
    return slide_rhs(R, t, x, dx);
}

/* Outputs yo at (t, x), and the mean-square ripple ro an ideal relay adds
 * to them while switches slide; U holds the inputs afterwards.  0 if a
 * sliding solve failed. */
int sample(run *R, double t, const double *x, int64_t nslide, double *yo,
           double *ro, double *yb)
{
    const smt_model *m = R->m;
    double *V0 = ROW(R->V, 0);
    for (int64_t i = 0; i < m->no; i++)
        ro[i] = 0.0;
    if (nslide == 0) {
        m->eval_all(t, x, R->pk, R->Y, R->U, V0);
        m->outputs(R->Y, yo);
        return 1;
    }
    int ok = slide_rhs(R, t, x, V0);
    m->eval_all(t, x, R->pk, R->Y, R->U, V0);
    m->outputs(R->Y, yo);
    /* outputs are affine in each switch value: dy/dsigma from one more
     * evaluation per sliding switch */
    for (int64_t k = 0; k < m->nind; k++) {
        if (R->slide[k]) {
            double v = py_min(1.0, py_max(-1.0, R->sig[k]));
            set_mode(R, k, v + 1.0);
            m->eval_all(t, x, R->pk, R->Y, R->U, V0);
            m->outputs(R->Y, yb);
            set_mode(R, k, v);
            for (int64_t i = 0; i < m->no; i++) {
                double d = yb[i] - yo[i];
                ro[i] += d * d * (1.0 - v * v);
            }
        }
    }
    m->eval_all(t, x, R->pk, R->Y, R->U, V0);
    return ok;
}

/* How far the nearest switch is from switching (negative once one has). */
double margin(const run *R, const double *g, double hyst)
{
    double v = INFINITY;
    for (int64_t k = 0; k < R->m->nind; k++) {
        double w;
        if (R->slide[k]) {
            w = 1.0 - fabs(R->sig[k]);
        } else if (R->mode[k] == 0.0) {      /* at rest on zero */
            w = hyst - fabs(g[k]);
        } else {
            w = R->mode[k] * g[k];
            if (w < 0.0 && w >= -R->band[k])
                w = 0.0;
        }
        v = py_min(v, w);
    }
    if (R->m->nzi > 0)
        v = py_min(v, indicator_margin(R, g));
    return v;
}

/* Derivatives of switch k's signal g at (t, x) with the switch at -1 and
 * at +1 (into dm, dp). */
static void derivs(run *R, int64_t k, double t, const double *x, double g,
                   int64_t nslide, double *dm, double *dp)
{
    const smt_model *m = R->m;
    const int64_t nx = R->nx;
    double *U = R->U, *V = R->V;
    set_mode(R, k, -1.0);
    rhs(R, t, x, nslide, ROW(V, 0));
    double e = step_scale(x, ROW(V, 0), nx);
    e = (t + e) - t;
    shift(x, ROW(V, 0), e, ROW(V, 1), nx);
    m->eval_dx(t + e, ROW(V, 1), R->pk, R->Y, U, ROW(V, 2));
    double minus = (U[m->rows[k]] - g) / e;
    set_mode(R, k, 1.0);
    rhs(R, t, x, nslide, ROW(V, 2));
    for (int64_t i = 0; i < nx; i++)
        ROW(V, 2)[i] -= ROW(V, 0)[i];
    e = step_scale(x, ROW(V, 2), nx);
    shift(x, ROW(V, 2), e, ROW(V, 1), nx);
    m->eval_dx(t, ROW(V, 1), R->pk, R->Y, U, ROW(V, 0));
    *dm = minus;
    *dp = minus + (U[m->rows[k]] - g) / e;
}

static int64_t log_event(run *R, int64_t n, double t, int64_t k, double kind)
{
    if (n < R->ev_cap) {
        R->EV[n * 3 + 0] = t;
        R->EV[n * 3 + 1] = (double)k;
        R->EV[n * 3 + 2] = kind;
    }
    return n + 1;
}

/* First and second derivative of switch k's signal with the switch held
 * at value (a signal whose first derivative does not feel it). */
static void second_derivs(run *R, int64_t k, double value, double t,
                          const double *x, double g, int64_t nslide,
                          double *gdot, double *gddot)
{
    const smt_model *m = R->m;
    const int64_t nx = R->nx;
    double *U = R->U, *V = R->V;
    set_mode(R, k, value);
    rhs(R, t, x, nslide, ROW(V, 0));
    double e = step_scale(x, ROW(V, 0), nx);
    e = (t + e) - t;
    shift(x, ROW(V, 0), e, ROW(V, 1), nx);
    rhs(R, t + e, ROW(V, 1), nslide, ROW(V, 2));
    double gd = (U[m->rows[k]] - g) / e;
    /* grad g . f' (f' the field's derivative along itself) ... */
    for (int64_t i = 0; i < nx; i++)
        ROW(V, 3)[i] = (ROW(V, 2)[i] - ROW(V, 0)[i]) / e;
    double e2 = step_scale(x, ROW(V, 3), nx);
    shift(x, ROW(V, 3), e2, ROW(V, 1), nx);
    m->eval_dx(t, ROW(V, 1), R->pk, R->Y, U, ROW(V, 4));
    double gdd = (U[m->rows[k]] - g) / e2;
    /* ... plus the curvature of g along (1, f) */
    double e3 = 1e3 * step_scale(x, ROW(V, 0), nx);
    shift(x, ROW(V, 0), e3, ROW(V, 1), nx);
    m->eval_dx(t + e3, ROW(V, 1), R->pk, R->Y, U, ROW(V, 4));
    double gp = U[m->rows[k]];
    shift(x, ROW(V, 0), -e3, ROW(V, 1), nx);
    m->eval_dx(t - e3, ROW(V, 1), R->pk, R->Y, U, ROW(V, 4));
    *gdot = gd;
    *gddot = gdd + (gp - 2.0 * g + U[m->rows[k]]) / (e3 * e3);
}

/* Set switch k, whose signal g is at zero, where the field takes it: the
 * side both fields point to, sliding if they point at each other, heading
 * if they point apart; at order two once its crossings accumulate (Zeno).
 * Returns the number sliding; *nev counts the events. */
static int64_t decide(run *R, int64_t k, double t, const double *x,
                      double g, int64_t nslide, int64_t *nev, double heading,
                      double hyst, double excursion)
{
    double dm, dp;
    derivs(R, k, t, x, g, nslide, &dm, &dp);
    R->band[k] = 0.0;
    if (dp < 0.0 && dm > 0.0) {
        R->slide[k] = 1;
        R->rd[k] = 1;
        *nev = log_event(R, *nev, t, k, EVENT_SLIDE_START);
        return nslide + 1;
    }
    if (dp == dm) {
        double gd_m, gdd_m, gd_p, gdd_p;
        second_derivs(R, k, -1.0, t, x, g, nslide, &gd_m, &gdd_m);
        second_derivs(R, k, 1.0, t, x, g, nslide, &gd_p, &gdd_p);
        double least = py_min(fabs(gdd_m), fabs(gdd_p));
        if (gdd_p < 0.0 && gdd_m > 0.0
                && gd_m * gd_m <= 2.0 * least * excursion) {
            R->slide[k] = 1;
            R->rd[k] = 2;
            *nev = log_event(R, *nev, t, k, EVENT_SLIDE_START);
            return nslide + 1;
        }
        if (g == 0.0 && dp == 0.0 && gd_m == 0.0 && gd_p == 0.0
                && gdd_m == 0.0 && gdd_p == 0.0) {
            /* at rest on zero whatever the switch: the sign of 0 */
            R->mode[k] = 0.0;
            set_mode(R, k, 0.0);
            *nev = log_event(R, *nev, t, k, EVENT_CROSSING);
            return nslide;
        }
    }
    if (dp >= 0.0 && dm >= 0.0 && (dp > 0.0 || dm > 0.0))
        R->mode[k] = 1.0;
    else if (dp <= 0.0 && dm <= 0.0 && (dp < 0.0 || dm < 0.0))
        R->mode[k] = -1.0;
    else
        R->mode[k] = heading;
    if (R->mode[k] * g < 0.0)
        /* heading for a side the signal has not reached (a rounding-size
         * drift): tolerated until it gets there */
        R->band[k] = 2.0 * fabs(g) + hyst;
    set_mode(R, k, R->mode[k]);
    *nev = log_event(R, *nev, t, k, EVENT_CROSSING);
    return nslide;
}

/* Switch what has switched at the located instant (t, x).  Returns the
 * number sliding; *ok is 0 if the sliding solve failed. */
int64_t apply_events(run *R, double t, const double *x, int64_t nslide,
                     int64_t *nev, double hyst, double excursion, int *ok)
{
    const int64_t nind = R->m->nind;
    double *gs = R->gs;
    *ok = rhs(R, t, x, nslide, ROW(R->V, 0));
    signals(R, R->U, gs);
    int64_t nleft = 0;
    for (int64_t k = 0; k < nind; k++) {
        if (R->slide[k] && fabs(R->sig[k]) >= 1.0) {
            R->slide[k] = 0;
            R->rd[k] = 0;
            nslide -= 1;
            R->mode[k] = R->sig[k] > 0.0 ? 1.0 : -1.0;
            set_mode(R, k, R->mode[k]);
            R->band[k] = 2.0 * fabs(gs[k]) + hyst;
            *nev = log_event(R, *nev, t, k, EVENT_SLIDE_END);
            R->left[nleft] = k;
            nleft += 1;
        }
    }
    for (int64_t k = 0; k < nind; k++) {
        if (R->slide[k])
            continue;
        int just_left = 0;
        for (int64_t j = 0; j < nleft; j++)
            if (R->left[j] == k)
                just_left = 1;
        if (just_left)
            continue;
        if (R->mode[k] == 0.0) {
            if (fabs(gs[k]) > hyst)
                nslide = decide(R, k, t, x, gs[k], nslide, nev,
                                gs[k] > 0.0 ? 1.0 : -1.0, hyst, excursion);
            continue;
        }
        double w = R->mode[k] * gs[k];
        if (w < 0.0 && w < -R->band[k])
            nslide = decide(R, k, t, x, gs[k], nslide, nev, -R->mode[k],
                            hyst, excursion);
    }
    return nslide;
}

/* Lock every switch on the side its signal starts on; one starting at zero
 * is decided as at an event.  Returns the number sliding. */
int64_t start_modes(run *R, double t, const double *x, int64_t *nev)
{
    const int64_t nind = R->m->nind;
    double *gs = R->gs;
    R->m->eval_dx(t, x, R->pk, R->Y, R->U, ROW(R->V, 0));
    signals(R, R->U, gs);
    for (int64_t k = 0; k < nind; k++) {
        R->mode[k] = gs[k] >= 0.0 ? 1.0 : -1.0;
        set_mode(R, k, R->mode[k]);
    }
    int64_t nslide = 0;
    *nev = 0;
    for (int64_t k = 0; k < nind; k++)
        if (gs[k] == 0.0)
            nslide = decide(R, k, t, x, 0.0, nslide, nev, 1.0, 0.0, 0.0);
    return nslide;
}

static double phi(run *R, double th, double t, double h, const double *x,
                  const double *Q, double *xd, int64_t nslide, double hyst)
{
    dense_at(x, Q, th, xd, R->nx);
    rhs(R, t + th * h, xd, nslide, ROW(R->V, 0));
    signals(R, R->U, R->gs);
    return margin(R, R->gs, hyst);
}

/* First instant in [a, b] (fractions of the step) where a switch has
 * switched: Illinois' regula falsi on the margin, to 1e-12 relative in
 * time.  Returns the end of the final bracket (already switched). */
double locate(run *R, double a, double b, double t, double h,
              const double *x, const double *Q, double *xd, int64_t nslide,
              double hyst)
{
    double fa = phi(R, a, t, h, x, Q, xd, nslide, hyst);
    if (fa < 0.0)
        return a;
    double fb = phi(R, b, t, h, x, Q, xd, nslide, hyst);
    if (!(fb < 0.0))
        return b;
    double tol = 1e-12 * py_max(1.0, fabs(t)) / h;
    int side = 0;
    for (int it = 0; it < 200; it++) {
        if (b - a <= tol)
            break;
        double c = b - fb * (b - a) / (fb - fa);
        if (!(a < c && c < b))
            c = 0.5 * (a + b);
        double fc = phi(R, c, t, h, x, Q, xd, nslide, hyst);
        if (fc < 0.0) {
            b = c;
            fb = fc;
            if (side == -1)
                fa *= 0.5;
            side = -1;
        } else {
            a = c;
            fa = fc;
            if (side == 1)
                fb *= 0.5;
            side = 1;
        }
    }
    return b;
}
