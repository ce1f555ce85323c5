# Built-in retarget map "max" (docs/motion.md): compiled into libmocap (body/CMakeLists.txt),
# selected by --map max or by its signature.
name: max
signature: [Hips, LHipJoint, LeftHip, LeftKnee, LeftAnkle, LeftShoulder, LeftElbow, LeftWrist, Neck]
up_axis: y
root: [LeftHip, RightHip]
vectors:
  pelvis_left: {from: RightHip, to: LeftHip}
  pelvis_up: {joint: Hips, axis: [0, 1, 0]}
  trunk: {from: Hips, to: Neck}
  shoulders: {from: RightShoulder, to: LeftShoulder}
  head: {from: Neck, to: Head_end}
  head_forward: {joint: Head, axis: [0, 0, 1]}
  left_upper_arm: {from: LeftShoulder, to: LeftElbow}
  left_forearm: {from: LeftElbow, to: LeftWrist}
  left_hand: {from: LeftWrist, to: LFingers}
  right_upper_arm: {from: RightShoulder, to: RightElbow}
  right_forearm: {from: RightElbow, to: RightWrist}
  right_hand: {from: RightWrist, to: RFingers}
  left_thigh: {from: LeftHip, to: LeftKnee}
  left_shank: {from: LeftKnee, to: LeftAnkle}
  left_foot: {from: LeftAnkle, to: LeftToe}
  right_thigh: {from: RightHip, to: RightKnee}
  right_shank: {from: RightKnee, to: RightAnkle}
  right_foot: {from: RightAnkle, to: RightToe}
