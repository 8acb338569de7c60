# yaml-language-server: $schema=../fpik_codegen/spec/arm.schema.json
# The PR2's torso and right arm read from its URDF (examples/urdf/pr2.urdf, from example-robot-data;
# licence and source in examples/urdf/README.md): 8 joints, the first one prismatic (the torso
# lift), two of them continuous (forearm and wrist roll, no limits). Fixed joints sit before the
# first movable joint (base_footprint -> base_link), inside the chain (r_upper_arm_joint,
# r_forearm_joint) and after the last one (the gripper palm and tool frame): all are folded into
# the neighbouring transforms. Head, laser, left arm and the gripper's mimic joints are off the chain.
name: pr2_right_arm
urdf: {file: urdf/pr2.urdf, base: base_footprint, tip: r_gripper_tool_frame}
points:
  tool: {frame: tool}                                   # r_gripper_tool_frame
  elbow: {frame: r_elbow_flex_link}
  forearm: {frame: r_forearm_link, offset: [0.321, 0, 0]}   # a link after a fixed joint
solvers:
  tool: {points: [tool], variant: transposed}
