# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json
# Universal Robots UR5, a 6-joint industrial arm in standard (distal) DH.
# DH parameters as published by Universal Robots ("DH parameters for calculations of kinematics
# and dynamics", UR support article). roboticstoolbox-python's models.DH.UR5 differs in d1: it uses
# 0.089459 m where UR publishes 0.089159 m (the other values agree).
name: ur5
convention: standard
parameters:
  d1: 0.089159      # base height [m]
  a2: -0.425        # upper arm [m]
  a3: -0.39225      # forearm [m]
  d4: 0.10915       # wrist 1 offset [m]
  d5: 0.09465       # wrist 2 offset [m]
  d6: 0.0823        # wrist 3 to flange [m]
joints:
  - {name: shoulder_pan, type: revolute, d: d1, a: 0, alpha: pi/2, limits: [-2*pi, 2*pi]}
  - {name: shoulder_lift, type: revolute, d: 0, a: a2, alpha: 0, limits: [-2*pi, 2*pi]}
  - {name: elbow, type: revolute, d: 0, a: a3, alpha: 0, limits: [-pi, pi]}
  - {name: wrist_1, type: revolute, d: d4, a: 0, alpha: pi/2, limits: [-2*pi, 2*pi]}
  - {name: wrist_2, type: revolute, d: d5, a: 0, alpha: -pi/2, limits: [-2*pi, 2*pi]}
  - {name: wrist_3, type: revolute, d: d6, a: 0, alpha: 0, limits: [-2*pi, 2*pi]}
points:
  tool: {frame: tool}
  wrist: {frame: 3}           # wrist centre region, origin of frame 3
# Eq. 1 (pose, tool, ...): the certified default A (-2/S), 10 iterations, limits clamped; pose, ik:
# the tool frame's pose.
solvers:
  pose: {pose: tool, length: 0.3, predictor: linear}
  # The Gauss-Newton method (the default of a solver that names only its task): one damped
  # Gauss-Newton step per trajectory step, solved by conjugate gradients (no matrix inverted).
  ik: {pose: tool}
  tool: {points: [tool], variant: transposed, predictor: linear}
  arm: {points: [tool, wrist], variant: transposed, weights: [1.0, 0.5]}
