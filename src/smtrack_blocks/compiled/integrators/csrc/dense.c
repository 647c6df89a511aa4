/* A step's dense output, and the RMS norm of the error control. */
#include <math.h>

#include "engine.h"
#include "tableaus.h"

/* Coefficients of the step's dense output, x(t + th h) = x + th (Q0 + th
 * (Q1 + th (Q2 + th Q3))): once per step, not per sample.  K is 7 x nx. */
void dense_prepare(int64_t method, const double *x, const double *xn,
                   const double *K, double h, double *Q, int64_t nx)
{
    if (method == SMT_DOPRI5) {
        /* scipy's RK45 dense output: fourth order in th */
        for (int m = 0; m < 4; m++) {
            for (int64_t i = 0; i < nx; i++) {
                double q = 0.0;
                for (int j = 0; j < 7; j++)
                    q += K[j * nx + i] * P_DP[j][m];
                Q[m * nx + i] = h * q;
            }
        }
    } else {
        /* cubic Hermite between (x, K[0]) and (xn, K[3]) */
        for (int64_t i = 0; i < nx; i++) {
            Q[i] = h * K[i];
            Q[nx + i] = 3.0 * (xn[i] - x[i])
                        - h * (2.0 * K[i] + K[3 * nx + i]);
            Q[2 * nx + i] = 2.0 * (x[i] - xn[i])
                            + h * (K[i] + K[3 * nx + i]);
            Q[3 * nx + i] = 0.0;
        }
    }
}

void dense_at(const double *x, const double *Q, double th, double *out,
              int64_t nx)
{
    for (int64_t i = 0; i < nx; i++)
        out[i] = x[i] + th * (Q[i] + th * (Q[nx + i] + th * (Q[2 * nx + i]
                                                   + th * Q[3 * nx + i])));
}

double rms(const double *v, int64_t n)
{
    double s = 0.0;
    for (int64_t i = 0; i < n; i++)
        s += v[i] * v[i];
    return sqrt(s / (double)imax(n, 1));
}
