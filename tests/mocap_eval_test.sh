#!/bin/sh
# mocap-eval's command line (run by mocap_eval_test.cmake): exit codes (0 ok, 1 bad input with
# one line naming the file, 2 bad usage) and its outputs. Usage: mocap_eval_test.sh TOOL WORK_DIR
set -u
tool=$1
work=$2
rm -rf "$work"
mkdir -p "$work/seq/truth" "$work/result" "$work/bad"
fail() { echo "FAIL: $*"; exit 1; }

# Truth: 15 joints over 20 frames; the result is the truth 3 cm higher.
awk 'BEGIN {
  split("head neck torso left_shoulder right_shoulder left_elbow right_elbow left_wrist right_wrist left_hip right_hip left_knee right_knee left_ankle right_ankle", n, " ");
  print "frame,time,joint,x,y,z" > "'"$work"'/seq/truth/joints.csv";
  print "frame,time,joint,x,y,z" > "'"$work"'/result/joints.csv";
  for (k = 0; k < 20; k++) for (j = 1; j <= 15; j++) {
    x = 0.01 * k + 0.02 * (j % 3); y = 1.7 - 0.1 * j; z = 0.005 * j;
    printf "%d,%g,%s,%g,%g,%g\n", k, k / 30, n[j], x, y, z > "'"$work"'/seq/truth/joints.csv";
    printf "%d,%g,%s,%g,%g,%g\n", k, k / 30, n[j], x, y + 0.03, z > "'"$work"'/result/joints.csv";
  } }'

expect() {  # expect CODE ARGS...: runs the tool, checks the exit code, keeps stderr in $err
  code=$1; shift
  "$tool" "$@" > "$work/stdout" 2> "$work/stderr"
  got=$?
  [ "$got" -eq "$code" ] || fail "exit $got (wanted $code) for: $* ; stderr: $(cat "$work/stderr")"
}

expect 0 --result "$work/result" --truth "$work/seq" --json "$work/metrics.json" \
  --chart "$work/chart.png"
grep -q "mean (15)" "$work/stdout" || fail "no table on stdout"
grep -Eq '"mpjpe_mm": (29\.99|30[.,])' "$work/metrics.json" || fail "mpjpe is not 30 mm: $(head -3 "$work/metrics.json")"
for key in mpjpe13_mm per_joint_mm mpjpe_offset_corrected_mm pck10 effective_ratio \
           reinit_fraction ms_per_frame frames; do
  grep -q "\"$key\"" "$work/metrics.json" || fail "no key $key"
done
grep -q '"alignment"' "$work/metrics.json" && fail "alignment without --align rigid"
[ -s "$work/chart.png" ] || fail "no chart"

expect 0 --result "$work/result" --truth "$work/seq" --json "$work/rigid.json" --align rigid
grep -q '"alignment"' "$work/rigid.json" || fail "no alignment with --align rigid"

# Bad usage.
expect 2 --result "$work/result"
expect 2 --result "$work/result" --truth "$work/seq" --align affine
expect 2 --result "$work/result" --truth "$work/seq" --frobnicate

# Bad input: one line naming the file.
bad_input() {  # bad_input WORD ARGS...
  word=$1; shift
  expect 1 "$@"
  [ "$(wc -l < "$work/stderr")" -eq 1 ] || fail "not one line: $(cat "$work/stderr")"
  grep -q "$word" "$work/stderr" || fail "'$word' not named: $(cat "$work/stderr")"
}
bad_input "bad/joints.csv" --result "$work/bad" --truth "$work/seq"
printf 'frame,time,joint,x,y,z\n0,0,head,nan,1,2\n' > "$work/bad/joints.csv"
bad_input "bad/joints.csv" --result "$work/bad" --truth "$work/seq"
printf 'frame,time,joint,x,y,z\n0,0,nose,0,1,2\n' > "$work/bad/joints.csv"
bad_input "bad/joints.csv" --result "$work/bad" --truth "$work/seq"
awk -F, 'NR == 1 { print; next } { $1 = $1 + 1000; print }' OFS=, "$work/result/joints.csv" \
  > "$work/bad/joints.csv"
bad_input "no frame in common" --result "$work/bad" --truth "$work/seq"
bad_input "truth/joints.csv" --result "$work/result" --truth "$work/result"
echo '{"frames": ' > "$work/bad/summary.json"
cp "$work/result/joints.csv" "$work/bad/joints.csv"
bad_input "summary.json" --result "$work/bad" --truth "$work/seq"
echo "mocap-eval command line: ok"
