# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json
# The 3-DOF arm of Faitli & Tar, "Solution of the inverse kinematic task of a robot-arm based on a
# 'quasi-differential' fixed-point transformation method" (Figure 1, eqs. 2-3, Table 1).
# Standard DH table that reproduces eq. 3 (and eq. 2 with its z-row misprint corrected):
#   x = c1 (L2 c2 + L3 c23), y = s1 (L2 c2 + L3 c23), z = L1 - L2 s2 - L3 s23.
name: paper_arm
convention: standard
parameters: {L1: 1.5, L2: 0.8, L3: 0.5}    # link lengths [m], Table 1
joints:
  - {name: q1, type: revolute, d: L1, a: 0, alpha: -pi/2, limits: [-pi, pi]}
  - {name: q2, type: revolute, d: 0, a: L2, alpha: 0, limits: [-pi, pi]}
  - {name: q3, type: revolute, d: 0, a: L3, alpha: 0, limits: [-pi, pi]}
points:
  tool: {frame: tool}     # end of the third link (the paper's x_3v)
  elbow: {frame: 2}       # end point of the second link, for the extended-x variant
# Table 1's A and D explicitly; the paper iterates without joint limits (limits: ignore).
solvers:
  tool: {points: [tool], method: fixed_point, variant: transposed, A: -1, D: 0.3, limits: ignore}
  extended: {points: [tool, elbow], method: fixed_point, variant: transposed, A: -1, D: 0.3,
             limits: ignore}
  # Beside the paper's method: the Gauss-Newton method on the extended task (damped Gauss-Newton
  # steps solved by conjugate gradients, one per trajectory step, no matrix inverted).
  newton: {points: [tool, elbow]}
