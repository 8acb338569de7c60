/*
 * Embedded example: track the paper's scan with the generated float fixed-point solvers.
 *
 * The nominal joints follow the scan of the paper's experiment (1 kHz):
 *   q1 = 0.9 sin(2 pi 0.1 t), q2 = 0.3 + 0.4 sin(2 pi 0.15 t), q3 = 0.8 sin(2 pi 0.25 t),
 * the targets are their tool (and elbow) positions, and the generated solvers track them from the
 * known start: "tool" and "extended" (eq. 1) with 10 iterations per step, "newton" (the
 * Gauss-Newton method on the extended task) with its default of 1. All memory is static; the
 * solver itself allocates nothing.
 *
 * Hosted builds (FPIK_HOSTED defined: a PC, or 32-bit ARM Linux under qemu-arm) print one line per
 * step: "<solver> <k> <q1> <q2> <q3> <error>". The bare-metal Cortex-M4 build prints nothing; it
 * leaves the results in q_tool / q_extended / q_newton for a debugger and returns the worst
 * status.
 */
#include <math.h>
#include <stddef.h>

#include "paper_arm_solver.h"

#ifdef FPIK_HOSTED
#include <stdio.h>
#endif

#ifndef STEPS
#define STEPS 2000
#endif
#define N PAPER_ARM_N_JOINTS
#define RATE 1000.0

typedef paper_arm_real real;

static real x_tool[STEPS * PAPER_ARM_TOOL_DIM];
static real x_extended[STEPS * PAPER_ARM_EXTENDED_DIM];
static real q_tool[STEPS * N];
static real q_extended[STEPS * N];
static real err_tool[STEPS];
static real err_extended[STEPS];
static real q_newton[STEPS * N];
static real err_newton[STEPS];

static void nominal(size_t k, real q[N])
{
    const double two_pi = 6.283185307179586;
    const double t = (double)k / RATE;
    q[0] = (real)(0.9 * sin(two_pi * 0.1 * t));
    q[1] = (real)(0.3 + 0.4 * sin(two_pi * 0.15 * t));
    q[2] = (real)(0.8 * sin(two_pi * 0.25 * t));
}

static int worst(int a, int b)
{
    return a > b ? a : b;
}

int main(void)
{
    const paper_arm_fp_config cfg = PAPER_ARM_FP_CONFIG_DEFAULT;
    const paper_arm_fp_config newton = PAPER_ARM_NEWTON_CONFIG_DEFAULT;
    real q0[N];
    size_t k;
    int status;
    for (k = 0; k < STEPS; ++k) {
        real q[N];
        nominal(k, q);
        paper_arm_position_tool(q, NULL, x_tool + k * PAPER_ARM_TOOL_DIM);
        paper_arm_position_tool(q, NULL, x_extended + k * PAPER_ARM_EXTENDED_DIM);
        paper_arm_position_elbow(q, NULL, x_extended + k * PAPER_ARM_EXTENDED_DIM + 3);
    }
    nominal(0, q0);
    status = paper_arm_tool_track(STEPS, x_tool, q0, q_tool, err_tool, NULL, &cfg);
    status = worst(status, paper_arm_extended_track(STEPS, x_extended, q0, q_extended,
                                                    err_extended, NULL, &cfg));
    status = worst(status, paper_arm_newton_track(STEPS, x_extended, q0, q_newton, err_newton,
                                                  NULL, &newton));
#ifdef FPIK_HOSTED
    for (k = 0; k < STEPS; ++k) {
        const real *q = q_tool + k * N;
        printf("tool %u %.9g %.9g %.9g %.9g\n", (unsigned)k, (double)q[0], (double)q[1],
               (double)q[2], (double)err_tool[k]);
    }
    for (k = 0; k < STEPS; ++k) {
        const real *q = q_extended + k * N;
        printf("extended %u %.9g %.9g %.9g %.9g\n", (unsigned)k, (double)q[0], (double)q[1],
               (double)q[2], (double)err_extended[k]);
    }
    for (k = 0; k < STEPS; ++k) {
        const real *q = q_newton + k * N;
        printf("newton %u %.9g %.9g %.9g %.9g\n", (unsigned)k, (double)q[0], (double)q[1],
               (double)q[2], (double)err_newton[k]);
    }
    printf("status %d\n", status);
    return status > PAPER_ARM_FP_MAX_ITER ? 1 : 0;
#else
    return status;
#endif
}
