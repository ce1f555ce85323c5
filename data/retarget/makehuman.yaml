# Built-in retarget map "makehuman" (docs/motion.md): compiled into libmocap (body/CMakeLists.txt),
# selected by --map makehuman or by its signature.
name: makehuman
signature: [root, upperleg01.L, lowerleg01.L, foot.L, upperarm01.L, lowerarm01.L, wrist.L, neck01,
            head]
up_axis: z
root: [upperleg01.L, upperleg01.R]
vectors:
  pelvis_left: {from: upperleg01.R, to: upperleg01.L}
  pelvis_up: {joint: root, axis: [0, 0, 1]}
  trunk: {from: [upperleg01.L, upperleg01.R], to: neck01}
  shoulders: {from: upperarm01.R, to: upperarm01.L}
  head: {joint: head, axis: [0, 0, 1]}
  head_forward: {joint: head, axis: [0, -1, 0]}
  left_upper_arm: {from: upperarm01.L, to: lowerarm01.L}
  left_forearm: {from: lowerarm01.L, to: wrist.L}
  left_hand: {from: wrist.L, to: finger3-1.L}
  right_upper_arm: {from: upperarm01.R, to: lowerarm01.R}
  right_forearm: {from: lowerarm01.R, to: wrist.R}
  right_hand: {from: wrist.R, to: finger3-1.R}
  left_thigh: {from: upperleg01.L, to: lowerleg01.L}
  left_shank: {from: lowerleg01.L, to: foot.L}
  left_foot: {from: foot.L, to: toe3-1.L}
  right_thigh: {from: upperleg01.R, to: lowerleg01.R}
  right_shank: {from: lowerleg01.R, to: foot.R}
  right_foot: {from: foot.R, to: toe3-1.R}
