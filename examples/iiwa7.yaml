# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json
# KUKA LBR iiwa 7 R800, a 7-joint arm, read from its URDF (examples/urdf/kuka_iiwa.urdf, as shipped
# in pybullet_data; licence and source in examples/urdf/README.md). Seven revolute joints, no
# fixed joints; the URDF's rpy values such as 1.57079632679 are kept exactly as written.
name: iiwa7
urdf: {file: urdf/kuka_iiwa.urdf, base: lbr_iiwa_link_0, tip: lbr_iiwa_link_7}
points:
  tool: {frame: tool}
  elbow: {frame: lbr_iiwa_link_4}   # origin of link 4 (the elbow joint's frame)
  wrist: {frame: lbr_iiwa_link_6}
# Eq. 1 (pose, tool, ...): the certified default A (-2/S), 10 iterations, limits clamped; pose, ik:
# the tool frame's pose.
solvers:
  pose: {pose: tool, length: 0.3, predictor: linear}
  # The Gauss-Newton method (the default of a solver that names only its task): one damped
  # Gauss-Newton step per trajectory step, solved by conjugate gradients (no matrix inverted).
  ik: {pose: tool}
  tool: {points: [tool], variant: transposed, predictor: linear}
