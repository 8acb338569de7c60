/* Timing harness of benchmarks/bench_kinematics.py: ns per position_jacobian_tool call of the
 * paper arm for three implementations, each in its own translation unit compiled with the same
 * flags (so none is inlined into the loop):
 *
 *   generated    paper_arm_position_jacobian_tool          (fpik-gen, <name>_kinematics.c)
 *   handwritten  handwritten_position_jacobian_tool        (eqs. 2-3 by hand)
 *   casadi       paper_arm_casadi_position_jacobian_tool   (CasADi's Function.generate)
 *
 * Usage: bench_harness [repetitions]. Each repetition times one sweep over M random
 * configurations per implementation, in rotating order; the minimum and median per call are
 * printed as JSON together with the largest difference between the implementations' results.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "paper_arm_casadi.h"
#include "paper_arm_handwritten.h"
#include "paper_arm_kinematics.h"

#define M 65536 /* distinct configurations: too many for branch predictors to learn */
#define IMPLS 3

static double q[M * 3], pos[IMPLS][M * 3], jac[IMPLS][M * 9];
static const double lengths[3] = {1.5, 0.8, 0.5};
static const paper_arm_params params = {1.5, 0.8, 0.5};

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void sweep(int impl)
{
    int i;
    if (impl == 0) {
        for (i = 0; i < M; ++i)
            paper_arm_position_jacobian_tool(q + 3 * i, &params, pos[0] + 3 * i, jac[0] + 9 * i);
    } else if (impl == 1) {
        for (i = 0; i < M; ++i)
            handwritten_position_jacobian_tool(q + 3 * i, lengths, pos[1] + 3 * i, jac[1] + 9 * i);
    } else {
        casadi_int iw[paper_arm_casadi_position_jacobian_tool_SZ_IW + 1];
        casadi_real w[paper_arm_casadi_position_jacobian_tool_SZ_W + 1];
        const casadi_real *arg[paper_arm_casadi_position_jacobian_tool_SZ_ARG];
        casadi_real *res[paper_arm_casadi_position_jacobian_tool_SZ_RES];
        arg[1] = lengths;
        for (i = 0; i < M; ++i) {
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
    static const char *names[IMPLS] = {"generated", "handwritten", "casadi"};
    int reps = argc > 1 ? atoi(argv[1]) : 50;
    double *times[IMPLS];
    double diff_hw = 0.0, diff_casadi = 0.0;
    unsigned long state = 12345u;
    int i, r, k, impl;

    for (i = 0; i < 3 * M; ++i) { /* uniform in [-pi, pi): the joint limits */
        state = state * 6364136223846793005ul + 1442695040888963407ul;
        q[i] = ((double)(state >> 11) / 9007199254740992.0 * 2.0 - 1.0) * 3.141592653589793;
    }
    for (impl = 0; impl < IMPLS; ++impl) {
        times[impl] = malloc(sizeof(double) * (size_t)reps);
        sweep(impl); /* warm up */
    }
    for (r = 0; r < reps; ++r) {
        for (k = 0; k < IMPLS; ++k) {
            double t0, t1;
            impl = (r + k) % IMPLS;
            t0 = now();
            sweep(impl);
            t1 = now();
            times[impl][r] = (t1 - t0) / M * 1e9;
        }
    }
    for (i = 0; i < M; ++i) {
        for (k = 0; k < 3; ++k) {
            diff_hw = fmax(diff_hw, fabs(pos[0][3 * i + k] - pos[1][3 * i + k]));
            diff_casadi = fmax(diff_casadi, fabs(pos[0][3 * i + k] - pos[2][3 * i + k]));
        }
        for (k = 0; k < 9; ++k) { /* CasADi's jac is column-major */
            int row = k / 3, col = k % 3;
            diff_hw = fmax(diff_hw, fabs(jac[0][9 * i + k] - jac[1][9 * i + k]));
            diff_casadi = fmax(diff_casadi, fabs(jac[0][9 * i + k] - jac[2][9 * i + 3 * col + row]));
        }
    }
    printf("{");
    for (impl = 0; impl < IMPLS; ++impl) {
        qsort(times[impl], (size_t)reps, sizeof(double), compare);
        printf("\"%s\": {\"min\": %.3f, \"median\": %.3f}, ", names[impl], times[impl][0],
               times[impl][reps / 2]);
        free(times[impl]);
    }
    printf("\"max_diff_handwritten\": %.3g, \"max_diff_casadi\": %.3g}\n", diff_hw, diff_casadi);
    return 0;
}
