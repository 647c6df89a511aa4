/*
 * plant.c - the point-mass pursuer plant, per axis i:
 *
 *     M x_i'' + c x_i' + a_i sin(w_i t + phi_i) = u_i
 *
 * States x_i, v_i = x_i'.  Model Exchange uses model_derivatives; the
 * Co-Simulation step (model_step) is the exact solution for an input held
 * over the step, including the sinusoidal disturbance (see the note above
 * model_step).
 *
 * With SMT_WALL (export_plant(..., wall=...), Model Exchange only) axis 0
 * has an end stop at x_0 = wall: the mass meets it (event indicator
 * wall - x_0), leaves it with `restitution` times its impact speed, and
 * stays on it (pinned: x_0' = v_0' = 0) once that speed is below
 * `rest_speed` while the net force pushes it there; it is released when
 * the net force turns away (event indicator: that force).
 */
#include <math.h>
#include <stdio.h>
#include "model.h"

VarKind model_kind(unsigned vr)
{
    if (vr == VR_TIME) return KIND_TIME;
#if SMT_WALL
    if (vr == VR_WALL || vr == VR_RESTITUTION || vr == VR_REST_SPEED)
        return KIND_PARAMETER;
    if (vr == VR_GAP || vr == VR_PUSH) return KIND_OUTPUT;
    if (vr >= VR_WALL) return KIND_INVALID;
#endif
    if (vr < VR_U) return KIND_PARAMETER;
    if (vr < VR_X) return KIND_INPUT;
    if (vr < VR_DER_X) return KIND_STATE;
    if (vr < MODEL_NVR) return KIND_DERIVATIVE;
    return KIND_INVALID;
}

/* Every variable is a scalar Float64. */
VarType model_type(unsigned vr) { (void)vr; return TYPE_FLOAT64; }
size_t model_size(unsigned vr) { (void)vr; return 1; }

#if SMT_WALL
/* Net force on axis 0 at rest (v_0 = 0): what pushes the mass on the wall. */
static double push(double t, const double *v)
{
    return v[VR_U] - v[VR_AMPLITUDE] * sin(v[VR_FREQUENCY] * t + v[VR_PHASE]);
}

void model_event_indicators(double t, const double *v, double *z)
{
    const int pinned = v[VR_PINNED] != 0.0;
    z[0] = pinned ? 1.0 : v[VR_WALL] - v[VR_X];
    z[1] = pinned ? push(t, v) : 1.0;
}

void model_compute(double t, double *v)
{
    double z[2];
    model_event_indicators(t, v, z);
    v[VR_GAP] = z[0];
    v[VR_PUSH] = z[1];
}

void model_event_update(double t, double *v, EventResult *result)
{
    result->again = result->terminate = result->states_changed = 0;
    result->next_time = INFINITY;
    if (v[VR_PINNED] != 0.0) {
        if (push(t, v) <= 0.0) v[VR_PINNED] = 0.0;      /* released */
        return;
    }
    if (v[VR_X] >= v[VR_WALL] && v[VR_V] > 0.0) {        /* impact */
        v[VR_X] = v[VR_WALL];
        v[VR_V] = -v[VR_RESTITUTION] * v[VR_V];
        if (-v[VR_V] < v[VR_REST_SPEED] && push(t, v) > 0.0) {
            v[VR_V] = 0.0;
            v[VR_PINNED] = 1.0;
        }
        result->states_changed = 1;
    }
}
#else
/* The outputs are the states: nothing to compute. */
void model_compute(double t, double *v) { (void)t; (void)v; }

/* No events: no indicators, discrete states or time events. */
void model_event_indicators(double t, const double *v, double *z)
{
    (void)t; (void)v; (void)z;
}

void model_event_update(double t, double *v, EventResult *result)
{
    (void)t; (void)v;
    result->again = result->terminate = result->states_changed = 0;
    result->next_time = INFINITY;
}
#endif

int model_step_event(double t, const double *v) { (void)t; (void)v; return 0; }

/* Start values come from config.h, written at export time to match the
 * start attributes of modelDescription.xml. */
static const double DEFAULT_AMPLITUDE[SMT_N] = SMT_DEFAULT_AMPLITUDE;
static const double DEFAULT_FREQUENCY[SMT_N] = SMT_DEFAULT_FREQUENCY;
static const double DEFAULT_PHASE[SMT_N] = SMT_DEFAULT_PHASE;

void model_defaults(double *v)
{
    int i;
    for (i = 0; i < MODEL_NVR; i++) v[i] = 0.0;
    v[VR_MASS] = SMT_DEFAULT_MASS;
    v[VR_DAMPING] = SMT_DEFAULT_DAMPING;
#if SMT_WALL
    v[VR_WALL] = SMT_DEFAULT_WALL;
    v[VR_RESTITUTION] = SMT_DEFAULT_RESTITUTION;
    v[VR_REST_SPEED] = SMT_DEFAULT_REST_SPEED;
#endif
    for (i = 0; i < SMT_N; i++) {
        v[VR_AMPLITUDE + i] = DEFAULT_AMPLITUDE[i];
        v[VR_FREQUENCY + i] = DEFAULT_FREQUENCY[i];
        v[VR_PHASE + i] = DEFAULT_PHASE[i];
    }
}

int model_check(const double *v, char *message, size_t size)
{
    int i;
    if (!(isfinite(v[VR_MASS]) && v[VR_MASS] > 0.0)) {
        snprintf(message, size, "mass = %g must be finite and > 0", v[VR_MASS]);
        return 1;
    }
    if (!(isfinite(v[VR_DAMPING]) && v[VR_DAMPING] >= 0.0)) {
        snprintf(message, size, "damping = %g must be finite and >= 0",
                 v[VR_DAMPING]);
        return 1;
    }
#if SMT_WALL
    if (!(isfinite(v[VR_WALL]) && v[VR_RESTITUTION] >= 0.0
          && v[VR_RESTITUTION] <= 1.0 && v[VR_REST_SPEED] >= 0.0)) {
        snprintf(message, size, "wall = %g must be finite, restitution = %g "
                 "in [0, 1] and rest_speed = %g >= 0", v[VR_WALL],
                 v[VR_RESTITUTION], v[VR_REST_SPEED]);
        return 1;
    }
#endif
    for (i = VR_AMPLITUDE; i < VR_U; i++) {
        if (!isfinite(v[i])) {
            snprintf(message, size,
                     "disturbance parameter (value reference %d) = %g must be finite",
                     i, v[i]);
            return 1;
        }
    }
    return 0;
}

void model_derivatives(double t, const double *v, double *dx)
{
    const double m = v[VR_MASS], c = v[VR_DAMPING];
    int i;
    for (i = 0; i < SMT_N; i++) {
        const double f = v[VR_AMPLITUDE + i]
            * sin(v[VR_FREQUENCY + i] * t + v[VR_PHASE + i]);
        dx[i] = v[VR_V + i];
        dx[SMT_N + i] = (v[VR_U + i] - c * v[VR_V + i] - f) / m;
    }
#if SMT_WALL
    if (v[VR_PINNED] != 0.0) dx[0] = dx[SMT_N] = 0.0;   /* on the wall */
#endif
}

/* ---- exact held-input step ---------------------------------------------
 * Per axis, with k = c/M, b = u/M, g = a/M, theta1 = w (t + h) + phi,
 * alpha = -k h and beta = -i w h:
 *
 *   v1 = e^alpha v0 + h phi1(alpha) b - g h   Im(e^{i theta1} phi1(alpha + beta))
 *   x1 = x0 + h phi1(alpha) v0 + h^2 phi2(alpha) b
 *                                   - g h^2 Im(e^{i theta1} psi(alpha, beta))
 *
 * phi1(z) = (e^z - 1)/z, phi2(z) = (e^z - 1 - z)/z^2 and
 * psi(alpha, beta) = int_0^1 e^{beta r} (e^{alpha r} - 1)/alpha dr, the
 * double integral of the sinusoid against the damping kernel.  These are the
 * variation-of-constants integrals written so that no case (k = 0, w = 0, or
 * both small against 1/h) divides by a small number: phi1 uses expm1, psi
 * divides by the larger of |alpha|, |beta| or falls back to its series. */

typedef struct { double re, im; } cplx;

static cplx cmul(cplx a, cplx b)
{
    cplx r = { a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re };
    return r;
}

static cplx cdiv(cplx a, cplx b)
{
    /* Smith's algorithm: no overflow for large b */
    cplx r;
    if (fabs(b.re) >= fabs(b.im)) {
        double q = b.im / b.re, d = b.re + b.im * q;
        r.re = (a.re + a.im * q) / d;
        r.im = (a.im - a.re * q) / d;
    } else {
        double q = b.re / b.im, d = b.re * q + b.im;
        r.re = (a.re * q + a.im) / d;
        r.im = (a.im * q - a.re) / d;
    }
    return r;
}

static cplx csub(cplx a, cplx b)
{
    cplx r = { a.re - b.re, a.im - b.im };
    return r;
}

static cplx cexp_(cplx z)
{
    double e = exp(z.re);
    cplx r = { e * cos(z.im), e * sin(z.im) };
    return r;
}

/* (e^z - 1)/z for Re z <= 0, to full relative accuracy. */
static cplx phi1(cplx z)
{
    cplx num;
    double s;
    if (z.re == 0.0 && z.im == 0.0) {
        cplx one = { 1.0, 0.0 };
        return one;
    }
    s = sin(0.5 * z.im);
    /* e^x cos y - 1 = expm1(x) cos y - 2 sin^2(y/2): same signs for x <= 0 */
    num.re = expm1(z.re) * cos(z.im) - 2.0 * s * s;
    num.im = exp(z.re) * sin(z.im);
    return cdiv(num, z);
}

/* (e^a - 1 - a)/a^2 for real a <= 0. */
static double phi2(double a)
{
    if (fabs(a) < 0.1) {
        double term = 0.5, sum = 0.0;
        int m;
        for (m = 0; m < 12; m++) {      /* a^m/(m+2)! */
            sum += term;
            term *= a / (m + 3);
        }
        return sum;
    }
    return (expm1(a) - a) / (a * a);
}

static cplx psi(double alpha, double b)   /* beta = i b */
{
    const cplx A = { alpha, 0.0 }, B = { 0.0, b }, AB = { alpha, b };
    if (fabs(alpha) < 1e-3 && fabs(b) < 1e-3) {
        /* sum over m, j of alpha^m beta^j / ((m+1)! j! (m+j+2)) */
        cplx sum = { 0.0, 0.0 };
        double am = 1.0, fm = 1.0;      /* alpha^m, (m+1)! */
        int m, j;
        for (m = 0; m <= 6; m++) {
            cplx bj = { 1.0, 0.0 };
            double fj = 1.0;            /* j! */
            for (j = 0; m + j <= 6; j++) {
                double s = am / (fm * fj * (m + j + 2));
                sum.re += s * bj.re;
                sum.im += s * bj.im;
                bj = cmul(bj, B);
                fj *= (j + 1);
            }
            am *= alpha;
            fm *= (m + 2);
        }
        return sum;
    }
    if (fabs(alpha) >= fabs(b))
        return cdiv(csub(phi1(AB), phi1(B)), A);
    return cdiv(csub(cmul(cexp_(B), phi1(A)), phi1(AB)), B);
}

int model_step(double t, double h, double *v)
{
    const double m = v[VR_MASS], k = v[VR_DAMPING] / m, alpha = -k * h;
    const cplx calpha = { alpha, 0.0 };
    const double e = exp(alpha), p1 = phi1(calpha).re, p2 = phi2(alpha);
    int i;
    for (i = 0; i < SMT_N; i++) {
        const double b = v[VR_U + i] / m, g = v[VR_AMPLITUDE + i] / m;
        const double w = v[VR_FREQUENCY + i];
        const double theta1 = w * (t + h) + v[VR_PHASE + i];
        const double st = sin(theta1), ct = cos(theta1);
        const cplx lam = { alpha, -w * h };
        const cplx q1 = phi1(lam), q2 = psi(alpha, -w * h);
        const double x0 = v[VR_X + i], v0 = v[VR_V + i];
        /* Im(e^{i theta1} z) = sin(theta1) Re z + cos(theta1) Im z */
        v[VR_V + i] = e * v0 + h * p1 * b - g * h * (st * q1.re + ct * q1.im);
        v[VR_X + i] = x0 + h * p1 * v0 + h * h * p2 * b
                      - g * h * h * (st * q2.re + ct * q2.im);
    }
    return 0;
}
