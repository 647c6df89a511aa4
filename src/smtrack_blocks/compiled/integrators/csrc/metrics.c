/* The figures of metrics.summary, accumulated sample by sample.
 *
 * mi: [itail, row of the distance, ns, nu, rows of s..., rows of u...,
 * switch of each s component (-1: none)]; mf: [delta, s_tol].  acc: 0 d,
 * 1 tail max, 2 tail sum, 3 tail count, 4 last i with d > delta, 5 first i
 * with |s| <= tol, 6 sign changes, 7 tail sum |s|^2, 8 energy, 9 previous
 * |u|^2, 10 previous t, 11 s slid in the tail, 12 max d, 13 max |s|^2,
 * 14.. previous signs. */
#include <math.h>

#include "engine.h"

void smt_metric_start(double *acc, int64_t nacc)
{
    for (int64_t i = 0; i < nacc; i++)
        acc[i] = 0.0;
    acc[4] = -1.0;
    acc[5] = -1.0;
}

void smt_metric_add(double *acc, int64_t i, double t, const double *yo,
                    const double *ro, const uint8_t *slide,
                    const int64_t *mi, const double *mf)
{
    const int64_t itail = mi[0], ns = mi[2], nu = mi[3];
    double d = yo[mi[1]];
    acc[0] = d;
    double s2 = 0.0, r2 = 0.0;
    for (int64_t j = 0; j < ns; j++) {
        double v = yo[mi[4 + j]];
        s2 += v * v;
        r2 += ro[mi[4 + j]];
    }
    if (i >= itail) {
        if (i == itail || d > acc[1] || d != d)
            acc[1] = d;
        acc[2] += d;
        acc[3] += 1.0;
        acc[7] += s2 + r2;
        for (int64_t j = 0; j < ns; j++) {
            double sg = np_sign(yo[mi[4 + j]]);
            if (i > itail && sg != acc[14 + j])
                acc[6] += 1.0;
            acc[14 + j] = sg;
            int64_t k = mi[4 + ns + nu + j];
            if (k >= 0 && slide[k])
                acc[11] = 1.0;
        }
    }
    if (d > acc[12])
        acc[12] = d;
    if (s2 > acc[13])
        acc[13] = s2;
    if (d > mf[0])
        acc[4] = (double)i;
    if (acc[5] < 0.0 && sqrt(s2) <= mf[1])
        acc[5] = (double)i;
    double power = 0.0;
    for (int64_t j = 0; j < nu; j++) {
        double v = yo[mi[4 + ns + j]];
        power += v * v + ro[mi[4 + ns + j]];
    }
    if (i > 0)
        acc[8] += 0.5 * (power + acc[9]) * (t - acc[10]);
    acc[9] = power;
    acc[10] = t;
}

void smt_metric_finish(const double *acc, const double *T, int64_t nT,
                       const int64_t *mi, double *out, int64_t nout,
                       int64_t ok)
{
    if (!ok) {
        for (int64_t j = 0; j < nout; j++)
            out[j] = NAN;
        return;
    }
    const int64_t itail = mi[0];
    out[0] = acc[0];
    out[1] = acc[1];
    out[2] = acc[2] / acc[3];
    int64_t last = (int64_t)acc[4];
    if (last < 0)
        out[3] = T[0];
    else if (last == nT - 1)
        out[3] = NAN;
    else
        out[3] = T[last + 1];
    out[4] = acc[5] >= 0.0 ? T[(int64_t)acc[5]] : NAN;
    double span = T[nT - 1] - T[itail];
    if (acc[11] > 0.0)
        out[5] = INFINITY;
    else
        out[5] = span > 0 ? acc[6] / span : 0.0;
    out[6] = sqrt(acc[7] / acc[3]);
    out[7] = acc[8];
    out[8] = acc[12];
    out[9] = sqrt(acc[13]);
    if (mi[2] == 0)            /* no s among the outputs */
        out[4] = out[5] = out[6] = out[9] = NAN;
    if (mi[3] == 0)            /* no u */
        out[7] = NAN;
}
