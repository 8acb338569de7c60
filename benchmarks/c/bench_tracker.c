/* Timing harness for benchmarks/bench_tracking.py: the generated C tracker of the paper arm per
 * trajectory step, next to its arithmetic floor, one generated position_jacobian call per
 * iteration. The kinematics, the solver and this file are separate translation units built with
 * the same flags, so nothing is inlined into the timing loops.
 *
 * Usage: bench_tracker [repetitions]. Prints JSON: minimum ns per call / per step.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "paper_arm_solver.h"

#define STEPS 10000 /* 10 s of the paper's scan at 1 kHz */
#define M 1024

static double x_tool[STEPS * 3], x_ext[STEPS * 6], q_out[STEPS * 3], err[STEPS];
static double q_rand[M * 3], pos[M * 3], jac[M * 9];

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void nominal(int k, double q[3])
{
    const double t = k / 1000.0, two_pi = 6.283185307179586;
    q[0] = 0.9 * sin(two_pi * 0.1 * t);
    q[1] = 0.3 + 0.4 * sin(two_pi * 0.15 * t);
    q[2] = 0.8 * sin(two_pi * 0.25 * t);
}

int main(int argc, char **argv)
{
    const int reps = argc > 1 ? atoi(argv[1]) : 20;
    const paper_arm_fp_config cfg = {-1.0, 0.3, 0.0, 10};
    double best_chain = 1e30, best_pj_tool = 1e30, best_pj_elbow = 1e30, best_tool = 1e30, best_ext = 1e30;
    double q0[3], max_err_tool = 0.0, max_err_ext = 0.0;
    int i, r;
    for (i = 0; i < STEPS; ++i) {
        double q[3];
        nominal(i, q);
        paper_arm_position_tool(q, NULL, x_tool + 3 * i);
        paper_arm_position_tool(q, NULL, x_ext + 6 * i);
        paper_arm_position_elbow(q, NULL, x_ext + 6 * i + 3);
    }
    /* the floor is timed on configurations of the same trajectory: every 10th step */
    for (i = 0; i < M; ++i)
        nominal(10 * i, q_rand + 3 * i);
    nominal(0, q0);
    for (r = 0; r < reps; ++r) {
        double t0, t1;
        int k;
        t0 = now();
        for (k = 0; k < 10; ++k)
            for (i = 0; i < M; ++i)
                paper_arm_position_jacobian_tool(q_rand + 3 * i, NULL, pos + 3 * i, jac + 9 * i);
        t1 = now();
        if ((t1 - t0) / (10.0 * M) < best_pj_tool) best_pj_tool = (t1 - t0) / (10.0 * M);
        /* dependent chain: each call's q depends on the previous call's result (as in the
         * iteration, where q_new needs f(q) and J(q)); 10 calls per trajectory step */
        t0 = now();
        {
            double qc[3];
            qc[0] = q0[0]; qc[1] = q0[1]; qc[2] = q0[2];
            for (i = 0; i < STEPS; ++i) {
                for (k = 0; k < 10; ++k) {
                    paper_arm_position_jacobian_tool(qc, NULL, pos, jac);
                    qc[0] += 1e-9 * pos[0];
                    qc[1] += 1e-9 * jac[4];
                    qc[2] += 1e-9 * jac[8];
                }
            }
        }
        t1 = now();
        if ((t1 - t0) / STEPS < best_chain) best_chain = (t1 - t0) / STEPS;
        t0 = now();
        for (k = 0; k < 10; ++k)
            for (i = 0; i < M; ++i)
                paper_arm_position_jacobian_elbow(q_rand + 3 * i, NULL, pos + 3 * i, jac + 9 * i);
        t1 = now();
        if ((t1 - t0) / (10.0 * M) < best_pj_elbow) best_pj_elbow = (t1 - t0) / (10.0 * M);
        t0 = now();
        paper_arm_tool_track(STEPS, x_tool, q0, q_out, err, NULL, &cfg);
        t1 = now();
        if ((t1 - t0) / STEPS < best_tool) best_tool = (t1 - t0) / STEPS;
        for (i = 0; i < STEPS; ++i)
            if (err[i] > max_err_tool) max_err_tool = err[i];
        t0 = now();
        paper_arm_extended_track(STEPS, x_ext, q0, q_out, err, NULL, &cfg);
        t1 = now();
        if ((t1 - t0) / STEPS < best_ext) best_ext = (t1 - t0) / STEPS;
        for (i = 0; i < STEPS; ++i)
            if (err[i] > max_err_ext) max_err_ext = err[i];
    }
    printf("{\"chain_10_tool_ns\": %.2f, \"position_jacobian_tool_ns\": %.2f, \"position_jacobian_elbow_ns\": %.2f, "
           "\"tool_step_ns\": %.2f, \"extended_step_ns\": %.2f, "
           "\"tool_max_error_m\": %.6g, \"extended_max_error_m\": %.6g, \"check\": %.6g}\n",
           1e9 * best_chain, 1e9 * best_pj_tool, 1e9 * best_pj_elbow, 1e9 * best_tool, 1e9 * best_ext,
           max_err_tool, max_err_ext, pos[0] + jac[0]);
    return 0;
}
