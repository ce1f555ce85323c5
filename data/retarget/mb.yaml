# Built-in retarget map "mb" (docs/motion.md): compiled into libmocap (body/CMakeLists.txt),
# selected by --map mb or by its signature.
name: mb
signature: [Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftArm, LeftForeArm, LeftHand, Neck1]
up_axis: y
root: [LeftUpLeg, RightUpLeg]
vectors:
  pelvis_left: {from: RightUpLeg, to: LeftUpLeg}
  pelvis_up: {joint: Hips, axis: [0, 1, 0]}
  trunk: {from: Hips, to: Neck1}
  shoulders: {from: RightArm, to: LeftArm}
  head: {from: Neck1, to: Head_end}
  head_forward: {joint: Head, axis: [0, 0, 1]}
  left_upper_arm: {from: LeftArm, to: LeftForeArm}
  left_forearm: {from: LeftForeArm, to: LeftHand}
  left_hand: {from: LeftHand, to: LeftHandIndex1}
  right_upper_arm: {from: RightArm, to: RightForeArm}
  right_forearm: {from: RightForeArm, to: RightHand}
  right_hand: {from: RightHand, to: RightHandIndex1}
  left_thigh: {from: LeftUpLeg, to: LeftLeg}
  left_shank: {from: LeftLeg, to: LeftFoot}
  left_foot: {from: LeftFoot, to: LeftToeBase}
  right_thigh: {from: RightUpLeg, to: RightLeg}
  right_shank: {from: RightLeg, to: RightFoot}
  right_foot: {from: RightFoot, to: RightToeBase}
