/* Timing harness of benchmarks/bench_kinematics.py: ns per position_jacobian_tool call of the
 * paper arm for three implementations, each in its own translation unit compiled with the same
 * flags (so none is inlined into the loop):
 *
 *   generated    paper_arm_position_jacobian_tool          (fpik-gen, <name>_kinematics.c)
 *   handwritten  handwritten_position_jacobian_tool        (eqs. 2-3 by hand)
 *   casadi       paper_arm_casadi_position_jacobian_tool   (CasADi's Function.generate)
 *   casadi_ad    paper_arm_casadi_ad_position_jacobian_tool  (CasADi C of the positions and
 *                their Jacobian by CasADi's own AD, as a CasADi user would write it)
 *   trig_only    just the sin and cos of q1, q2, q3: the floor every implementation shares
 *
 * Usage: bench_harness [repetitions]. Each repetition sweeps the M random configurations once
 * per implementation, chunk by chunk (see main); the ns per call are printed as JSON together with
 * the largest difference between the implementations' results.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "paper_arm_casadi.h"
#include "paper_arm_casadi_ad.h"
#include "paper_arm_handwritten.h"
#include "paper_arm_kinematics.h"

#define M 65536 /* distinct configurations: too many for branch predictors to learn */
#define IMPLS 5
#define CHUNK 1024
#define CHUNKS (M / CHUNK)

static double q[M * 3], pos[IMPLS][M * 3], jac[IMPLS][M * 9];
static const double lengths[3] = {1.5, 0.8, 0.5};
static const paper_arm_params params = {1.5, 0.8, 0.5};

/* Not static and in this unit: the compiler cannot drop the calls (their results are stored). */
void trig_only(const double qi[3], double out[6]);
void trig_only(const double qi[3], double out[6])
{
    const double q1 = qi[0], q2 = qi[1], q3 = qi[2]; /* before the stores, which may alias qi */
    out[0] = cos(q1);
    out[1] = sin(q1);
    out[2] = cos(q2);
    out[3] = sin(q2);
    out[4] = cos(q3);
    out[5] = sin(q3);
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void sweep(int impl, int begin, int end)
{
    int i;
    if (impl == 0) {
        for (i = begin; i < end; ++i)
            paper_arm_position_jacobian_tool(q + 3 * i, &params, pos[0] + 3 * i, jac[0] + 9 * i);
    } else if (impl == 1) {
        for (i = begin; i < end; ++i)
            handwritten_position_jacobian_tool(q + 3 * i, lengths, pos[1] + 3 * i, jac[1] + 9 * i);
    } else if (impl == 4) {
        for (i = begin; i < end; ++i)
            trig_only(q + 3 * i, jac[4] + 9 * i);
    } else if (impl == 3) {
        casadi_int iw[paper_arm_casadi_ad_position_jacobian_tool_SZ_IW + 1];
        casadi_real w[paper_arm_casadi_ad_position_jacobian_tool_SZ_W + 1];
        const casadi_real *arg[paper_arm_casadi_ad_position_jacobian_tool_SZ_ARG];
        casadi_real *res[paper_arm_casadi_ad_position_jacobian_tool_SZ_RES];
        arg[1] = lengths;
        for (i = begin; i < end; ++i) {
            arg[0] = q + 3 * i;
            res[0] = pos[3] + 3 * i;
            res[1] = jac[3] + 9 * i;
            paper_arm_casadi_ad_position_jacobian_tool(arg, res, iw, w, 0);
        }
    } else {
        casadi_int iw[paper_arm_casadi_position_jacobian_tool_SZ_IW + 1];
        casadi_real w[paper_arm_casadi_position_jacobian_tool_SZ_W + 1];
        const casadi_real *arg[paper_arm_casadi_position_jacobian_tool_SZ_ARG];
        casadi_real *res[paper_arm_casadi_position_jacobian_tool_SZ_RES];
        arg[1] = lengths;
        for (i = begin; i < end; ++i) {
            arg[0] = q + 3 * i;
            res[0] = pos[2] + 3 * i;
            res[1] = jac[2] + 9 * i;
            paper_arm_casadi_position_jacobian_tool(arg, res, iw, w, 0);
        }
    }
}

static int compare(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    static const char *names[IMPLS] = {"generated", "handwritten", "casadi", "casadi_ad",
                                             "trig_only"};
    static double best[IMPLS][CHUNKS];
    int reps = argc > 1 ? atoi(argv[1]) : 50;
    double *totals[IMPLS];
    double diff_hw = 0.0, diff_casadi = 0.0, diff_ad = 0.0;
    unsigned long state = 12345u;
    int i, r, c, k, impl;

    for (i = 0; i < 3 * M; ++i) { /* uniform in [-pi, pi): the joint limits */
        state = state * 6364136223846793005ul + 1442695040888963407ul;
        q[i] = ((double)(state >> 11) / 9007199254740992.0 * 2.0 - 1.0) * 3.141592653589793;
    }
    for (impl = 0; impl < IMPLS; ++impl) {
        totals[impl] = calloc((size_t)reps, sizeof(double));
        for (c = 0; c < CHUNKS; ++c) best[impl][c] = 1e300;
        sweep(impl, 0, M); /* warm up */
    }
    /* Chunks of CHUNK configurations, the implementations interleaved chunk by chunk in rotating
     * order. "min": per chunk the fastest of all repetitions, summed (robust against other load
     * on the machine); "median": the median over repetitions of the whole sweep. */
    for (r = 0; r < reps; ++r) {
        for (c = 0; c < CHUNKS; ++c) {
            for (k = 0; k < IMPLS; ++k) {
                double t0, t1;
                impl = (r + c + k) % IMPLS;
                t0 = now();
                sweep(impl, c * CHUNK, (c + 1) * CHUNK);
                t1 = now();
                best[impl][c] = fmin(best[impl][c], t1 - t0);
                totals[impl][r] += t1 - t0;
            }
        }
    }
    for (i = 0; i < M; ++i) {
        for (k = 0; k < 3; ++k) {
            diff_hw = fmax(diff_hw, fabs(pos[0][3 * i + k] - pos[1][3 * i + k]));
            diff_casadi = fmax(diff_casadi, fabs(pos[0][3 * i + k] - pos[2][3 * i + k]));
            diff_ad = fmax(diff_ad, fabs(pos[0][3 * i + k] - pos[3][3 * i + k]));
        }
        for (k = 0; k < 9; ++k) { /* CasADi's jac is column-major */
            int row = k / 3, col = k % 3;
            diff_hw = fmax(diff_hw, fabs(jac[0][9 * i + k] - jac[1][9 * i + k]));
            diff_casadi = fmax(diff_casadi, fabs(jac[0][9 * i + k] - jac[2][9 * i + 3 * col + row]));
            diff_ad = fmax(diff_ad, fabs(jac[0][9 * i + k] - jac[3][9 * i + 3 * col + row]));
        }
    }
    printf("{");
    for (impl = 0; impl < IMPLS; ++impl) {
        double sum = 0.0;
        for (c = 0; c < CHUNKS; ++c) sum += best[impl][c];
        qsort(totals[impl], (size_t)reps, sizeof(double), compare);
        printf("\"%s\": {\"min\": %.3f, \"median\": %.3f}, ", names[impl], sum / M * 1e9,
               totals[impl][reps / 2] / M * 1e9);
        free(totals[impl]);
    }
    printf("\"max_diff_handwritten\": %.3g, \"max_diff_casadi\": %.3g, "
           "\"max_diff_casadi_ad\": %.3g}\n",
           diff_hw, diff_casadi, diff_ad);
    return 0;
}
