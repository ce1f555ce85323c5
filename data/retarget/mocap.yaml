# Built-in retarget map "mocap" (docs/motion.md): compiled into libmocap (body/CMakeLists.txt),
# selected by --map mocap or by its signature.
name: mocap
signature: [pelvis, abdomen, chest, head, left_upper_arm, left_forearm, left_thigh, left_shank]
up_axis: y
root: [left_thigh, right_thigh]
vectors:
  pelvis_left: {from: right_thigh, to: left_thigh}
  pelvis_up: {joint: pelvis, axis: [0, 1, 0]}
  trunk: {from: pelvis, to: head}
  shoulders: {from: right_upper_arm, to: left_upper_arm}
  head: {from: head, to: head_end}
  head_forward: {joint: head, axis: [0, 0, 1]}
  left_upper_arm: {from: left_upper_arm, to: left_forearm}
  left_forearm: {from: left_forearm, to: left_hand}
  left_hand: {from: left_hand, to: left_hand_end}
  right_upper_arm: {from: right_upper_arm, to: right_forearm}
  right_forearm: {from: right_forearm, to: right_hand}
  right_hand: {from: right_hand, to: right_hand_end}
  left_thigh: {from: left_thigh, to: left_shank}
  left_shank: {from: left_shank, to: left_foot}
  left_foot: {joint: left_foot, axis: [0, -0.2079117, 0.9781476]}
  right_thigh: {from: right_thigh, to: right_shank}
  right_shank: {from: right_shank, to: right_foot}
  right_foot: {joint: right_foot, axis: [0, -0.2079117, 0.9781476]}
