/* Hand-written eqs. 2-3 of the paper arm: see paper_arm_handwritten.h. */
#include "paper_arm_handwritten.h"

#include <math.h>

void handwritten_position_jacobian_tool(const double q[3], const double L[3], double pos[3],
                                        double jac[9])
{
    const double L1 = L[0], L2 = L[1], L3 = L[2];
    const double c1 = cos(q[0]), s1 = sin(q[0]);
    const double c2 = cos(q[1]), s2 = sin(q[1]);
    const double c23 = cos(q[1] + q[2]), s23 = sin(q[1] + q[2]);
    const double l3c23 = L3 * c23, l3s23 = L3 * s23;
    const double r = L2 * c2 + l3c23; /* distance of the tool from the base axis */
    const double h = L2 * s2 + l3s23; /* drop of the tool below the shoulder */

    pos[0] = c1 * r;
    pos[1] = s1 * r;
    pos[2] = L1 - h;

    jac[0] = -s1 * r;
    jac[1] = -c1 * h;
    jac[2] = -c1 * l3s23;
    jac[3] = c1 * r;
    jac[4] = -s1 * h;
    jac[5] = -s1 * l3s23;
    jac[6] = 0.0;
    jac[7] = -r;
    jac[8] = -l3c23;
}
