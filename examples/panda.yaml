# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json
# Franka Emika Panda, a 7-joint arm in modified (proximal, Craig) DH, with the flange and hand
# rotation as a tool transform. Parameters from Franka's "Robot and interface specifications"
# (Denavit-Hartenberg parameters table of the FCI documentation): flange d = 0.107 m, and the
# hand mounted rotated by -pi/4 about the flange z axis.
name: panda
convention: modified
joints:
  - {name: q1, type: revolute, a: 0,       d: 0.333, alpha: 0,     limits: [-2.8973, 2.8973]}
  - {name: q2, type: revolute, a: 0,       d: 0,     alpha: -pi/2, limits: [-1.7628, 1.7628]}
  - {name: q3, type: revolute, a: 0,       d: 0.316, alpha: pi/2,  limits: [-2.8973, 2.8973]}
  - {name: q4, type: revolute, a: 0.0825,  d: 0,     alpha: pi/2,  limits: [-3.0718, -0.0698]}
  - {name: q5, type: revolute, a: -0.0825, d: 0.384, alpha: -pi/2, limits: [-2.8973, 2.8973]}
  - {name: q6, type: revolute, a: 0,       d: 0,     alpha: pi/2,  limits: [-0.0175, 3.7525]}
  - {name: q7, type: revolute, a: 0.088,   d: 0,     alpha: pi/2,  limits: [-2.8973, 2.8973]}
tool: {xyz: [0, 0, 0.107], rpy: [0, 0, -pi/4]}
points:
  tool: {frame: tool}
  elbow: {frame: 4}
  wrist: {frame: 5}
# Eq. 1 (pose, tool, ...): the certified default A (-2/S), 10 iterations, limits clamped; pose, ik:
# the hand frame's pose.
solvers:
  pose: {pose: tool, length: 0.3, predictor: linear}
  # The Gauss-Newton method (the default of a solver that names only its task): one damped
  # Gauss-Newton step per trajectory step, solved by conjugate gradients (no matrix inverted).
  ik: {pose: tool}
  tool: {points: [tool], variant: transposed, predictor: linear}
  extended: {points: [tool, elbow], variant: transposed}
