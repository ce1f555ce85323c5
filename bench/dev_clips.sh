# The development clips of bench/tracking_results.sh and bench/realtime.sh (sourced by both; needs
# $cmu, the shared CMU clip folder). name | motion | shape of builtin:default (every subject differs
# from the default build) | first motion frame (mb_* clips open with a rest-pose reference frame 0,
# which would make the first output frame jump). The CMU clips are the first 5 s of: cc_002_05
# punch/strike, cc_002_06 bend over and lift arm, max_131_03 start-hop-stop, mb_01_01 playground
# forward jumps (three joint-name conventions); --center keeps each inside the rig's view.
# shellcheck disable=SC2034  # used by the scripts that source this file
clips=(
  "swing|builtin:swing|height=1.82,shoulder_width=1.08,torso_girth=1.05"
  "turn-360|builtin:turn-360|height=1.62,hip_width=1.1,leg_length=0.95"
  "squat-stand|builtin:squat-stand|height=1.70,belly=1.2,leg_girth=1.1"
  "cmu-punch|$cmu/cc_002_05.bvh|height=1.78,arm_length=1.05,arm_girth=0.9"
  "cmu-bend|$cmu/cc_002_06.bvh|height=1.90,shoulder_width=1.1,leg_length=1.05"
  "cmu-hop|$cmu/max_131_03.bvh|height=1.66,torso_girth=0.92,head_size=1.05"
  "cmu-playground|$cmu/mb_01_01.bvh|height=1.74,hip_width=0.92,arm_length=0.95,belly=0.9|1"
)
