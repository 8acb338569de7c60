/* Timing harness of benchmarks/bench_kinematics.py, part 2: ns per position_jacobian_tool call
 * of one example arm, the current generator's C against the generator's before the angle sums
 * (from git, symbols prefixed with before_), each in its own translation unit, same flags.
 *
 * Built with -DARM=<name> -DN_JOINTS=<n> [-DHAS_PARAMS] -DHEADER='"<name>_kinematics.h"'
 * -DBEFORE_HEADER='"before_<name>_kinematics.h"'. Usage: bench_arm REPETITIONS MODE, MODE
 * random | smooth | dependent as in bench_harness.c (dependent: every joint value waits for the
 * previous call's jac[0]). Prints JSON.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include HEADER
#include BEFORE_HEADER

#define GLUE(a, b) a##b
#define NAME(a, b) GLUE(a, b)
#define AFTER_F NAME(ARM, _position_jacobian_tool)
#define BEFORE_F NAME(NAME(before_, ARM), _position_jacobian_tool)
#ifdef HAS_PARAMS
#define CALL(f, qi, p, j) f(qi, NULL, p, j)
#else
#define CALL(f, qi, p, j) f(qi, p, j)
#endif

#define M 16384
#define CHUNK 512
#define CHUNKS (M / CHUNK)
#define N N_JOINTS

static double q[M * N], pos[2][M * 3], jac[2][M * 3 * N];
static int dependent;

#define SWEEP(F, K)                                                                               \
    do {                                                                                          \
        double carry = jac[K][3 * N * (begin > 0 ? begin - 1 : 0)], qi[N];                        \
        for (i = begin; i < end; ++i) {                                                           \
            const double *at = q + N * i;                                                         \
            if (dependent) {                                                                      \
                for (k = 0; k < N; ++k) qi[k] = at[k] + 1e-300 * carry;                           \
                at = qi;                                                                          \
            }                                                                                     \
            CALL(F, at, pos[K] + 3 * i, jac[K] + 3 * N * i);                                      \
            carry = jac[K][3 * N * i];                                                            \
        }                                                                                         \
    } while (0)

static void sweep(int impl, int begin, int end)
{
    int i, k;
    if (impl == 0)
        SWEEP(AFTER_F, 0);
    else
        SWEEP(BEFORE_F, 1);
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
    static double best[2][CHUNKS];
    const int reps = argc > 1 ? atoi(argv[1]) : 30;
    const char *mode = argc > 2 ? argv[2] : "random";
    unsigned long state = 2024u;
    double diff = 0.0;
    int i, k, r, c, impl;

    dependent = strcmp(mode, "dependent") == 0;
    for (i = 0; i < N * M; ++i) {
        state = state * 6364136223846793005ul + 1442695040888963407ul;
        q[i] = ((double)(state >> 11) / 9007199254740992.0 * 2.0 - 1.0) * 3.141592653589793;
    }
    if (strcmp(mode, "random") != 0)
        for (i = 1; i < M; ++i)
            for (k = 0; k < N; ++k) q[N * i + k] = q[N * (i - 1) + k] + 1e-3 * q[N * i + k] / 3.2;
    for (impl = 0; impl < 2; ++impl) {
        for (c = 0; c < CHUNKS; ++c) best[impl][c] = 1e300;
        sweep(impl, 0, M);
    }
    for (r = 0; r < reps; ++r)
        for (c = 0; c < CHUNKS; ++c)
            for (k = 0; k < 2; ++k) {
                double t0, t1;
                impl = (r + c + k) % 2;
                t0 = now();
                sweep(impl, c * CHUNK, (c + 1) * CHUNK);
                t1 = now();
                best[impl][c] = fmin(best[impl][c], t1 - t0);
            }
    for (i = 0; i < M * 3; ++i) diff = fmax(diff, fabs(pos[0][i] - pos[1][i]));
    for (i = 0; i < M * 3 * N; ++i) diff = fmax(diff, fabs(jac[0][i] - jac[1][i]));
    printf("{\"mode\": \"%s\"", mode);
    for (impl = 0; impl < 2; ++impl) {
        double sum = 0.0;
        for (c = 0; c < CHUNKS; ++c) sum += best[impl][c];
        printf(", \"%s\": %.3f", impl == 0 ? "generated" : "before", sum / M * 1e9);
    }
    printf(", \"max_diff\": %.3g}\n", diff);
    return 0;
}
