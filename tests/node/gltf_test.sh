#!/bin/sh
# e2e/mocap_export_gltf_test: the glTF files of e2e/mocap_export_test through the Khronos
# validator and three.js's GLTFLoader (tests/node/gltf_check.mjs). Skips (77) without node, npm
# or a reachable registry. Usage: gltf_test.sh NPM_PREFIX EXPORT_TEST_DIR
set -u
prefix=$1
dir=$2
here=$(dirname "$0")
sh "$here/npm_install.sh" "$prefix" three@0.160.0 gltf-validator@2.0.0-dev.3.10 || exit $?
for f in "$dir/out/walk.gltf" "$dir/out/walk.glb" "$dir/out/gaps.glb"; do
  [ -f "$f" ] || { echo "FAIL: $f is missing (run e2e/mocap_export_test first)"; exit 1; }
done
node "$here/gltf_check.mjs" "$prefix" "$dir/r/joints.csv" 16 "$dir/out/walk.gltf" "$dir/out/walk.glb" || exit 1
node "$here/gltf_check.mjs" "$prefix" "$dir/r_gaps/joints.csv" 16 "$dir/out/gaps.glb" || exit 1
# The check must be able to fail: a wrong joint count and another result's joints are caught.
if node "$here/gltf_check.mjs" "$prefix" "$dir/r/joints.csv" 15 "$dir/out/walk.glb" >/dev/null 2>&1; then
  echo "FAIL: the check accepted 16 joints as 15"; exit 1
fi
if node "$here/gltf_check.mjs" "$prefix" "$dir/r_gaps/joints.csv" 16 "$dir/out/walk.glb" >/dev/null 2>&1; then
  echo "FAIL: the check accepted another result's motion"; exit 1
fi
echo "negative controls: a wrong joint count and another result's joints are caught"
