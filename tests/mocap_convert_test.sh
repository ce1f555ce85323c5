#!/bin/sh
# mocap-convert's command line (run by mocap_convert_test.cmake). Usage: TOOL WORK_DIR
set -u
tool=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

expect() {  # expect CODE ARGS...: runs the tool, checks the exit code, keeps stderr
  code=$1; shift
  "$tool" "$@" > "$work/stdout" 2> "$work/stderr"
  got=$?
  [ "$got" -eq "$code" ] || fail "exit $got (wanted $code) for: $* ; stderr: $(cat "$work/stderr")"
}
one_line_naming() {  # one_line_naming TEXT: stderr is one line that contains TEXT
  [ "$(wc -l < "$work/stderr")" -eq 1 ] || fail "stderr is not one line: $(cat "$work/stderr")"
  grep -qF "$1" "$work/stderr" || fail "stderr does not name $1: $(cat "$work/stderr")"
}

expect 2
expect 2 --out "$work/seq"
expect 2 "$work/x.oni"
expect 2 "$work/x.oni" --out "$work/seq" --bogus
expect 0 --help

expect 1 "$work/missing.oni" --out "$work/seq"
one_line_naming "$work/missing.oni: no such file"

printf 'not a recording' > "$work/garbage.oni"
expect 1 "$work/garbage.oni" --out "$work/seq"
one_line_naming "$work/garbage.oni: not an OpenNI recording"

# A header and a cut-off first record.
printf 'NI10\001\000\001\000\000\000\000\000\000\000\000\000\000\000\000\000\002\000\000\000NIR\000' \
  > "$work/truncated.oni"
expect 1 "$work/truncated.oni" --out "$work/seq"
one_line_naming "$work/truncated.oni: truncated"

expect 1 "$work/garbage.oni" --out "$work/seq" --rig "$work/missing.yaml"
one_line_naming "$work/missing.yaml: no such file"
[ -e "$work/seq" ] && fail "a sequence folder was left behind by a failed run"
echo "mocap-convert command line: ok"
