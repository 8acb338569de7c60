/* Hand-written kinematics of the paper arm (Faitli & Tar, eqs. 2-3, z row of eq. 2 corrected):
 *
 *   x = c1 (L2 c2 + L3 c23),  y = s1 (L2 c2 + L3 c23),  z = L1 - L2 s2 - L3 s23
 *
 * and its Jacobian (eq. 3), written the way one would by hand: sin/cos of q1, q2 and q2 + q3, the
 * reach r = L2 c2 + L3 c23 and height h = L2 s2 + L3 s23 shared. The baseline of
 * benchmarks/bench_kinematics.py. Same calling convention as the generated
 * paper_arm_position_jacobian_tool: q[3] [rad], L = {L1, L2, L3} [m], pos[3] [m], jac[9] row-major.
 */
#ifndef PAPER_ARM_HANDWRITTEN_H
#define PAPER_ARM_HANDWRITTEN_H

void handwritten_position_jacobian_tool(const double q[3], const double L[3], double pos[3],
                                        double jac[9]);

#endif /* PAPER_ARM_HANDWRITTEN_H */
