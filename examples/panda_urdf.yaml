# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json
# Franka Emika Panda read from its URDF (examples/urdf/panda.urdf, from example-robot-data; licence
# and source in examples/urdf/README.md), the same arm as examples/panda.yaml's DH table. The chain
# ends in three fixed joints (panda_joint8: the flange, panda_hand_joint: the hand turned by -pi/4,
# panda_hand_tcp_joint: the tool centre point 0.1034 m further), which fold into the tool
# transform; the fingers (one of them a <mimic> joint) hang off the chain and are ignored.
name: panda_urdf
urdf: {file: urdf/panda.urdf, base: panda_link0, tip: panda_hand_tcp}
points:
  tool: {frame: tool}                # panda_hand_tcp
  elbow: {frame: panda_link4}
  hand: {frame: panda_hand}          # a link after fixed joints: frame 7 and a constant transform
# Certified default A (-2/S), 10 iterations, joint limits clamped; pose: the tool frame's pose.
solvers:
  pose: {pose: tool, length: 0.3, predictor: linear}
  tool: {points: [tool], variant: transposed, predictor: linear}
