/* The scratch of one run: allocated per run, so that runs on several
 * threads share nothing. */
#include <stdlib.h>

#include "engine.h"

int run_alloc_work(run *R)
{
    const smt_model *m = R->m;
    const int64_t nx = R->nx, ni = R->ni;
    R->Y = calloc((size_t)imax(m->ny, 1), sizeof(double));
    R->U = calloc((size_t)imax(m->nu, 1), sizeof(double));
    R->W = calloc((size_t)(10 * imax(nx, 1)), sizeof(double));
    R->F = calloc((size_t)ni, sizeof(double));
    R->B = calloc((size_t)(ni * ni), sizeof(double));
    R->r = calloc((size_t)ni, sizeof(double));
    R->g0 = calloc((size_t)ni, sizeof(double));
    R->iw = calloc((size_t)ni, sizeof(int64_t));
    R->left = calloc((size_t)ni, sizeof(int64_t));
    R->V = calloc((size_t)(6 * imax(nx, 1)), sizeof(double));
    if (!R->Y || !R->U || !R->W || !R->F || !R->B || !R->r || !R->g0
            || !R->iw || !R->left || !R->V) {
        run_free_work(R);
        return 0;
    }
    return 1;
}

void run_free_work(run *R)
{
    free(R->Y); free(R->U); free(R->W); free(R->F); free(R->B);
    free(R->r); free(R->g0); free(R->iw); free(R->left); free(R->V);
    R->Y = R->U = R->W = R->F = R->B = R->r = R->g0 = R->V = NULL;
    R->iw = R->left = NULL;
}

int run_alloc_switches(run *R)
{
    const int64_t ni = R->ni;
    R->mode = malloc((size_t)ni * sizeof(double));
    R->sig = calloc((size_t)ni, sizeof(double));
    R->band = calloc((size_t)ni, sizeof(double));
    R->gs = calloc((size_t)ni, sizeof(double));
    R->slide = calloc((size_t)ni, sizeof(uint8_t));
    R->rd = calloc((size_t)ni, sizeof(int64_t));
    if (!R->mode || !R->sig || !R->band || !R->gs || !R->slide || !R->rd) {
        run_free_switches(R);
        return 0;
    }
    for (int64_t k = 0; k < ni; k++)
        R->mode[k] = 1.0;
    return 1;
}

void run_free_switches(run *R)
{
    free(R->mode); free(R->sig); free(R->band); free(R->gs);
    free(R->slide); free(R->rd);
    R->mode = R->sig = R->band = R->gs = NULL;
    R->slide = NULL;
    R->rd = NULL;
}
