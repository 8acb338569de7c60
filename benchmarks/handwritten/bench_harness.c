/* Timing harness of benchmarks/bench_kinematics.py: ns per position_jacobian_tool call of the
 * paper arm, each implementation in its own translation unit compiled with the same flags (so
 * none is inlined into the loop):
 *
 *   generated    paper_arm_position_jacobian_tool          (fpik-gen, <name>_kinematics.c)
 *   before       before_paper_arm_position_jacobian_tool   (the generator before angle sums,
 *                from git, symbols renamed; the figures say "n/a" without it)
 *   handwritten  handwritten_position_jacobian_tool        (eqs. 2-3 by hand)
 *   casadi       paper_arm_casadi_position_jacobian_tool   (CasADi's Function.generate)
 *   casadi_ad    paper_arm_casadi_ad_position_jacobian_tool  (CasADi C of the position and its
 *                Jacobian by CasADi's own AD, as a CasADi user would write it)
 *   trig_only    just the sin and cos of q1, q2, q2 + q3: the floor every implementation shares
 *
 * Usage: bench_harness REPETITIONS MODE, MODE one of
 *   random     M configurations uniform in [-pi, pi]^3: independent calls (throughput), too many
 *              distinct angles for the branch predictors inside sin/cos to learn
 *   smooth     a trajectory moving every joint by about 1e-3 rad per call, as a tracking loop
 *              evaluates the kinematics: still independent calls
 *   dependent  the same trajectory, each call's q waiting for the previous call's Jacobian
 *              (q + 1e-300 * jac[0], which changes no bit of q; jac[0] = -s1 (L2 c2 + L3 c23)
 *              reads all three joints): the latency of one call, as in the fixed-point
 *              iteration, where each iteration needs the previous one's result
 * Each repetition sweeps the configurations once per implementation, chunk by chunk (see main);
 * ns per call are printed as JSON with the largest difference from the generated results.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "paper_arm_casadi.h"
#include "paper_arm_casadi_ad.h"
#include "paper_arm_handwritten.h"
#include "paper_arm_kinematics.h"
#ifdef HAVE_BEFORE
#include "before_paper_arm_kinematics.h"
#endif

#define M 65536 /* configurations per sweep */
#define IMPLS 6
#define CHUNK 1024
#define CHUNKS (M / CHUNK)

enum { GENERATED, BEFORE, HANDWRITTEN, CASADI, CASADI_AD, TRIG_ONLY };

static double q[M * 3], pos[IMPLS][M * 3], jac[IMPLS][M * 9];
static const double lengths[3] = {1.5, 0.8, 0.5};
static const paper_arm_params params = {1.5, 0.8, 0.5};
#ifdef HAVE_BEFORE
static const before_paper_arm_params before_params = {1.5, 0.8, 0.5};
#endif
static int dependent;

/* Not static and in this unit: the compiler cannot drop the calls (their results are stored). */
void trig_only(const double qi[3], double p[3], double j[9]);
void trig_only(const double qi[3], double p[3], double j[9])
{
    const double q1 = qi[0], q2 = qi[1], q23 = qi[1] + qi[2];
    p[0] = cos(q1);
    p[1] = sin(q1);
    p[2] = cos(q2);
    j[0] = sin(q2);
    j[1] = cos(q23);
    j[8] = sin(q23);
}

static void casadi_generated(const double *qi, double *p, double *j)
{
    casadi_int iw[paper_arm_casadi_position_jacobian_tool_SZ_IW + 1];
    casadi_real w[paper_arm_casadi_position_jacobian_tool_SZ_W + 1];
    const casadi_real *arg[paper_arm_casadi_position_jacobian_tool_SZ_ARG];
    casadi_real *res[paper_arm_casadi_position_jacobian_tool_SZ_RES];
    arg[0] = qi;
    arg[1] = lengths;
    res[0] = p;
    res[1] = j;
    paper_arm_casadi_position_jacobian_tool(arg, res, iw, w, 0);
}

static void casadi_ad(const double *qi, double *p, double *j)
{
    casadi_int iw[paper_arm_casadi_ad_position_jacobian_tool_SZ_IW + 1];
    casadi_real w[paper_arm_casadi_ad_position_jacobian_tool_SZ_W + 1];
    const casadi_real *arg[paper_arm_casadi_ad_position_jacobian_tool_SZ_ARG];
    casadi_real *res[paper_arm_casadi_ad_position_jacobian_tool_SZ_RES];
    arg[0] = qi;
    arg[1] = lengths;
    res[0] = p;
    res[1] = j;
    paper_arm_casadi_ad_position_jacobian_tool(arg, res, iw, w, 0);
}

static int available(int impl)
{
#ifndef HAVE_BEFORE
    if (impl == BEFORE) return 0;
#endif
    return impl >= 0 && impl < IMPLS;
}

/* One call per configuration, the calls written out (no function pointer) so that every
 * implementation pays the same: a direct call into another translation unit. In dependent mode
 * every joint value waits for the previous call's jac[0]. */
#define SWEEP(CALL)                                                                               \
    do {                                                                                          \
        double carry = j[9 * (begin > 0 ? begin - 1 : 0)], qi[3];                                 \
        for (i = begin; i < end; ++i) {                                                           \
            const double *at = q + 3 * i;                                                         \
            if (dependent) {                                                                      \
                qi[0] = at[0] + 1e-300 * carry;                                                   \
                qi[1] = at[1] + 1e-300 * carry;                                                   \
                qi[2] = at[2] + 1e-300 * carry;                                                   \
                at = qi;                                                                          \
            }                                                                                     \
            CALL;                                                                                 \
            carry = j[9 * i];                                                                     \
        }                                                                                         \
    } while (0)

static void sweep(int impl, int begin, int end)
{
    double *p = pos[impl], *j = jac[impl];
    int i;
    switch (impl) {
    case GENERATED:
        SWEEP(paper_arm_position_jacobian_tool(at, &params, p + 3 * i, j + 9 * i));
        break;
#ifdef HAVE_BEFORE
    case BEFORE:
        SWEEP(before_paper_arm_position_jacobian_tool(at, &before_params, p + 3 * i, j + 9 * i));
        break;
#endif
    case HANDWRITTEN:
        SWEEP(handwritten_position_jacobian_tool(at, lengths, p + 3 * i, j + 9 * i));
        break;
    case CASADI:
        SWEEP(casadi_generated(at, p + 3 * i, j + 9 * i));
        break;
    case CASADI_AD:
        SWEEP(casadi_ad(at, p + 3 * i, j + 9 * i));
        break;
    default:
        SWEEP(trig_only(at, p + 3 * i, j + 9 * i));
        break;
    }
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int compare(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double difference(int impl)
{
    double d = 0.0;
    int i, k;
    for (i = 0; i < M; ++i) {
        for (k = 0; k < 3; ++k) d = fmax(d, fabs(pos[GENERATED][3 * i + k] - pos[impl][3 * i + k]));
        for (k = 0; k < 9; ++k) { /* CasADi's jac is column-major */
            int at = (impl == CASADI || impl == CASADI_AD) ? 3 * (k % 3) + k / 3 : k;
            d = fmax(d, fabs(jac[GENERATED][9 * i + k] - jac[impl][9 * i + at]));
        }
    }
    return d;
}

int main(int argc, char **argv)
{
    static const char *names[IMPLS] = {"generated", "before",    "handwritten",
                                       "casadi",    "casadi_ad", "trig_only"};
    static double best[IMPLS][CHUNKS];
    const int reps = argc > 1 ? atoi(argv[1]) : 50;
    const char *mode = argc > 2 ? argv[2] : "random";
    double *totals[IMPLS];
    unsigned long state = 12345u;
    int i, r, c, k, impl;

    dependent = strcmp(mode, "dependent") == 0;
    for (i = 0; i < 3 * M; ++i) { /* uniform in [-pi, pi): the joint limits */
        state = state * 6364136223846793005ul + 1442695040888963407ul;
        q[i] = ((double)(state >> 11) / 9007199254740992.0 * 2.0 - 1.0) * 3.141592653589793;
    }
    if (strcmp(mode, "random") != 0) { /* a path: about 1e-3 rad per joint and call */
        for (i = 1; i < M; ++i)
            for (k = 0; k < 3; ++k) q[3 * i + k] = q[3 * (i - 1) + k] + 1e-3 * q[3 * i + k] / 3.2;
    }
    for (impl = 0; impl < IMPLS; ++impl) {
        totals[impl] = calloc((size_t)reps, sizeof(double));
        for (c = 0; c < CHUNKS; ++c) best[impl][c] = 1e300;
        if (available(impl)) sweep(impl, 0, M); /* warm up */
    }
    /* Chunks of CHUNK configurations, the implementations interleaved chunk by chunk in rotating
     * order. "min": per chunk the fastest of all repetitions, summed (robust against other load
     * on the machine); "median": the median over repetitions of the whole sweep. */
    for (r = 0; r < reps; ++r) {
        for (c = 0; c < CHUNKS; ++c) {
            for (k = 0; k < IMPLS; ++k) {
                double t0, t1;
                impl = (r + c + k) % IMPLS;
                if (!available(impl)) continue;
                t0 = now();
                sweep(impl, c * CHUNK, (c + 1) * CHUNK);
                t1 = now();
                best[impl][c] = fmin(best[impl][c], t1 - t0);
                totals[impl][r] += t1 - t0;
            }
        }
    }
    printf("{\"mode\": \"%s\"", mode);
    for (impl = 0; impl < IMPLS; ++impl) {
        double sum = 0.0;
        if (!available(impl)) continue;
        for (c = 0; c < CHUNKS; ++c) sum += best[impl][c];
        qsort(totals[impl], (size_t)reps, sizeof(double), compare);
        printf(", \"%s\": {\"min\": %.3f, \"median\": %.3f, \"max_diff\": %.3g}", names[impl],
               sum / M * 1e9, totals[impl][reps / 2] / M * 1e9,
               impl == TRIG_ONLY ? 0.0 : difference(impl));
        free(totals[impl]);
    }
    printf("}\n");
    return 0;
}
