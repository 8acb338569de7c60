# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json
# The Stanford arm (Scheinman, 1969): 6 joints, standard DH, the third joint prismatic.
# DH table as given by Corke, "Robotics, Vision and Control" and roboticstoolbox-python's
# models.DH.Stanford (after Paul's and Kane's papers). Here it is mounted on a 0.5 m pedestal and
# turned 90 degrees about the vertical: that mount is the base transform.
name: stanford_arm
convention: standard
parameters:
  pedestal: 0.5     # height of the mounting pedestal [m]
base: {xyz: [0, 0, pedestal], rpy: [0, 0, pi/2]}
joints:
  - {name: q1, type: revolute, d: 0.412, a: 0, alpha: -pi/2, limits: [-170*pi/180, 170*pi/180]}
  - {name: q2, type: revolute, d: 0.154, a: 0, alpha: pi/2, limits: [-170*pi/180, 170*pi/180]}
  - {name: d3, type: prismatic, theta: -pi/2, a: 0.0203, alpha: 0, limits: [0.3048, 1.27]}
  - {name: q4, type: revolute, d: 0, a: 0, alpha: -pi/2, limits: [-170*pi/180, 170*pi/180]}
  - {name: q5, type: revolute, d: 0, a: 0, alpha: pi/2, limits: [-90*pi/180, 90*pi/180]}
  - {name: q6, type: revolute, d: 0.263, a: 0, alpha: 0, limits: [-170*pi/180, 170*pi/180]}
points:
  tool: {frame: tool}
  wrist: {frame: 3}
# Certified default A (-2/S), 10 iterations, joint limits clamped; pose: the tool frame's pose.
solvers:
  pose: {pose: tool, length: 0.3, predictor: linear}
  tool: {points: [tool], variant: transposed, predictor: linear}
