# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json
# Unimation Puma 560, a 6-joint arm with a spherical wrist, in standard (distal) DH.
# Kinematic parameters and joint limits as in P. Corke's Robotics Toolbox (roboticstoolbox-python
# models.DH.Puma560, after Corke & Armstrong-Helouvry, "A search for consensus among model
# parameters reported for the PUMA 560 robot", ICRA 1994). d5 = d6 = 0 and a4 = a5 = a6 = 0, so
# the tool frame's origin is the wrist centre.
name: puma560
convention: standard
parameters:
  d1: 0.67183       # shoulder height above the base [m]
  a2: 0.4318        # upper arm [m]
  d3: 0.15005       # shoulder offset [m]
  a3: 0.0203        # elbow offset [m]
  d4: 0.4318        # forearm [m]
joints:
  - {name: q1, type: revolute, d: d1, a: 0, alpha: pi/2, limits: [-160*pi/180, 160*pi/180]}
  - {name: q2, type: revolute, d: 0, a: a2, alpha: 0, limits: [-45*pi/180, 225*pi/180]}
  - {name: q3, type: revolute, d: d3, a: a3, alpha: -pi/2, limits: [-225*pi/180, 45*pi/180]}
  - {name: q4, type: revolute, d: d4, a: 0, alpha: pi/2, limits: [-110*pi/180, 170*pi/180]}
  - {name: q5, type: revolute, d: 0, a: 0, alpha: -pi/2, limits: [-100*pi/180, 100*pi/180]}
  - {name: q6, type: revolute, d: 0, a: 0, alpha: 0, limits: [-266*pi/180, 266*pi/180]}
points:
  tool: {frame: tool}         # the wrist centre (frames 4-6 share their origin)
  elbow: {frame: 2}           # origin of frame 2, at the elbow
# Eq. 1 (pose, tool, ...): the certified default A (-2/S), 10 iterations, limits clamped; pose, ik:
# the wrist frame's pose.
solvers:
  pose: {pose: tool, length: 0.3, predictor: linear}
  # The Gauss-Newton method (the default of a solver that names only its task): one damped
  # Gauss-Newton step per trajectory step, solved by conjugate gradients (no matrix inverted).
  ik: {pose: tool}
  tool: {points: [tool], variant: transposed, predictor: linear}
