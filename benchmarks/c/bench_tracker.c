/* Timing harness for benchmarks/bench_tracking.py: the generated C tracker of the paper arm per
 * trajectory step, next to its arithmetic floor, one generated position_jacobian call per
 * iteration, and next to the bare eq. 1 iteration (no checks, no reports, no limits: q += (A/2)
 * J^T (x - f(q)), 10 per step), written here twice: on the generated position_jacobian_tool
 * (sin/cos evaluated at every iterate) and on eqs. 2-3 by hand from sin/cos turned by each
 * iteration's step exactly as the generated tracker turns them (short or long polynomials by
 * the change, evaluated every 64th update). The kinematics, the solver and this file are
 * separate translation units built with the same flags, so nothing is inlined into the timing
 * loops except the hand-written turned kinematics, forced inline (the generated tracker's own
 * kinematics are static inline in its translation unit too).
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

/* eqs. 2-3 from sin/cos: sc = (s1, c1, s2, c2, s23, c23), Table 1 lengths */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline void pj_from_sc(const double sc[6], double pos[3], double jac[9])
{
    const double l1 = 1.5, l2 = 0.8, l3 = 0.5;
    const double r = l2 * sc[3] + l3 * sc[5];
    const double z = l2 * sc[2] + l3 * sc[4];
    pos[0] = sc[1] * r;
    pos[1] = sc[0] * r;
    pos[2] = l1 - z;
    jac[0] = -pos[1];
    jac[1] = -sc[1] * z;
    jac[2] = -sc[1] * l3 * sc[4];
    jac[3] = pos[0];
    jac[4] = -sc[0] * z;
    jac[5] = -sc[0] * l3 * sc[4];
    jac[6] = 0.0;
    jac[7] = -r;
    jac[8] = -l3 * sc[5];
}

/* the generated tracker's turn: sin, cos of a + d from those of a (short polynomials for
 * |d| < 2^-9, long ones for |d| < 1/16), else evaluated */
static inline void turn(double sc[2], double d, double angle)
{
    const double size = fabs(d);
    double sd, cm1;
    if (size < 0.001953125) {
        const double d2 = d * d;
        sd = d + d2 * d * (-0.16666666666666666 + d2 * 0.008333333333333333);
        cm1 = d2 * (-0.5 + d2 * 0.041666666666666664);
    } else if (size < 0.0625) {
        const double d2 = d * d;
        sd = d + d2 * d * (-0.16666666666666666 + d2 * (0.008333333333333333
            + d2 * (-0.0001984126984126984 + d2 * 2.7557319223985893e-06)));
        cm1 = d2 * (-0.5 + d2 * (0.041666666666666664 + d2 * (-0.001388888888888889
            + d2 * 2.48015873015873e-05)));
    } else {
        sc[0] = sin(angle);
        sc[1] = cos(angle);
        return;
    }
    {
        const double s0 = sc[0], c0 = sc[1];
        sc[0] = s0 + (s0 * cm1 + c0 * sd);
        sc[1] = c0 + (c0 * cm1 - s0 * sd);
    }
}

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
    double best_bare = 1e30, best_bare_turned = 1e30, bare_check = 0.0;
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
        /* the bare iteration on the generated kinematics */
        t0 = now();
        {
            double qc[3], pos_b[3], jac_b[9];
            qc[0] = q0[0]; qc[1] = q0[1]; qc[2] = q0[2];
            for (i = 0; i < STEPS; ++i) {
                const double *x = x_tool + 3 * i;
                for (k = 0; k < 10; ++k) {
                    double e0, e1, e2;
                    paper_arm_position_jacobian_tool(qc, NULL, pos_b, jac_b);
                    e0 = pos_b[0] - x[0]; e1 = pos_b[1] - x[1]; e2 = pos_b[2] - x[2];
                    qc[0] += -0.5 * (jac_b[0] * e0 + jac_b[3] * e1 + jac_b[6] * e2);
                    qc[1] += -0.5 * (jac_b[1] * e0 + jac_b[4] * e1 + jac_b[7] * e2);
                    qc[2] += -0.5 * (jac_b[2] * e0 + jac_b[5] * e1 + jac_b[8] * e2);
                }
            }
            bare_check += qc[0];
        }
        t1 = now();
        if ((t1 - t0) / STEPS < best_bare) best_bare = (t1 - t0) / STEPS;
        /* the bare iteration on hand-written kinematics from turned sin/cos */
        t0 = now();
        {
            double qc[3], pos_b[3], jac_b[9], sc[6];
            int turns = 0;
            qc[0] = q0[0]; qc[1] = q0[1]; qc[2] = q0[2];
            sc[0] = sin(qc[0]); sc[1] = cos(qc[0]);
            sc[2] = sin(qc[1]); sc[3] = cos(qc[1]);
            sc[4] = sin(qc[1] + qc[2]); sc[5] = cos(qc[1] + qc[2]);
            for (i = 0; i < STEPS; ++i) {
                const double *x = x_tool + 3 * i;
                for (k = 0; k < 10; ++k) {
                    double e0, e1, e2, n0, n1, n2;
                    pj_from_sc(sc, pos_b, jac_b);
                    e0 = pos_b[0] - x[0]; e1 = pos_b[1] - x[1]; e2 = pos_b[2] - x[2];
                    n0 = qc[0] - 0.5 * (jac_b[0] * e0 + jac_b[3] * e1 + jac_b[6] * e2);
                    n1 = qc[1] - 0.5 * (jac_b[1] * e0 + jac_b[4] * e1 + jac_b[7] * e2);
                    n2 = qc[2] - 0.5 * (jac_b[2] * e0 + jac_b[5] * e1 + jac_b[8] * e2);
                    if (turns == 63) { /* evaluated every 64th update, as the tracker does */
                        sc[0] = sin(n0); sc[1] = cos(n0);
                        sc[2] = sin(n1); sc[3] = cos(n1);
                        sc[4] = sin(n1 + n2); sc[5] = cos(n1 + n2);
                        turns = 0;
                    } else {
                        turn(sc + 0, n0 - qc[0], n0);
                        turn(sc + 2, n1 - qc[1], n1);
                        turn(sc + 4, (n1 - qc[1]) + (n2 - qc[2]), n1 + n2);
                        turns += 1;
                    }
                    qc[0] = n0; qc[1] = n1; qc[2] = n2;
                }
            }
            bare_check += qc[0];
        }
        t1 = now();
        if ((t1 - t0) / STEPS < best_bare_turned) best_bare_turned = (t1 - t0) / STEPS;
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
           "\"bare_step_ns\": %.2f, \"bare_turned_step_ns\": %.2f, "
           "\"tool_max_error_m\": %.6g, \"extended_max_error_m\": %.6g, \"check\": %.6g}\n",
           1e9 * best_chain, 1e9 * best_pj_tool, 1e9 * best_pj_elbow, 1e9 * best_tool, 1e9 * best_ext,
           1e9 * best_bare, 1e9 * best_bare_turned,
           max_err_tool, max_err_ext, pos[0] + jac[0] + bare_check);
    return 0;
}
