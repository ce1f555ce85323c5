# Built-in retarget map "cc" (docs/motion.md): compiled into libmocap (body/CMakeLists.txt),
# selected by --map cc or by its signature.
name: cc
signature: [CC_Base_Hip, CC_Base_Pelvis, CC_Base_L_Thigh, CC_Base_L_Calf, CC_Base_L_Upperarm,
            CC_Base_L_Forearm]
up_axis: y
root: [CC_Base_L_Thigh, CC_Base_R_Thigh]
vectors:
  pelvis_left: {from: CC_Base_R_Thigh, to: CC_Base_L_Thigh}
  pelvis_up: {joint: CC_Base_Pelvis, axis: [0, 1, 0]}
  trunk: {from: CC_Base_Hip, to: CC_Base_NeckTwist01}
  shoulders: {from: CC_Base_R_Upperarm, to: CC_Base_L_Upperarm}
  head: {joint: CC_Base_Head, axis: [0, 1, 0]}
  head_forward: {joint: CC_Base_Head, axis: [0, 0, 1]}
  left_upper_arm: {from: CC_Base_L_Upperarm, to: CC_Base_L_Forearm}
  left_forearm: {from: CC_Base_L_Forearm, to: CC_Base_L_Hand}
  left_hand: {from: CC_Base_L_Hand, to: CC_Base_L_Mid1}
  right_upper_arm: {from: CC_Base_R_Upperarm, to: CC_Base_R_Forearm}
  right_forearm: {from: CC_Base_R_Forearm, to: CC_Base_R_Hand}
  right_hand: {from: CC_Base_R_Hand, to: CC_Base_R_Mid1}
  left_thigh: {from: CC_Base_L_Thigh, to: CC_Base_L_Calf}
  left_shank: {from: CC_Base_L_Calf, to: CC_Base_L_Foot}
  left_foot: {from: CC_Base_L_Foot, to: CC_Base_L_ToeBase}
  right_thigh: {from: CC_Base_R_Thigh, to: CC_Base_R_Calf}
  right_shank: {from: CC_Base_R_Calf, to: CC_Base_R_Foot}
  right_foot: {from: CC_Base_R_Foot, to: CC_Base_R_ToeBase}
