#!/bin/sh
# Checks that BVH files from our writer load in three.js's BVHLoader with the same joints, frames
# and joint positions. Skips (exit 77) when node, npm or the `three` package are unavailable.
# Usage: bvh_threejs_test.sh NPM_PREFIX WORK_DIR WRITER [WRITER_ARGS...]
#   runs `WRITER WRITER_ARGS... WORK_DIR`, which writes NAME.bvh + NAME.json pairs into WORK_DIR.
set -u
npm_prefix=$1
work_dir=$2
shift 2
three_version=0.160.0  # pinned so the check does not change under us; cached in NPM_PREFIX

if ! command -v node >/dev/null 2>&1; then
  echo "SKIP: node is not installed"
  exit 77
fi
if [ ! -f "$npm_prefix/node_modules/three/examples/jsm/loaders/BVHLoader.js" ]; then
  if ! command -v npm >/dev/null 2>&1; then
    echo "SKIP: npm is not installed (needed once to fetch three@$three_version)"
    exit 77
  fi
  mkdir -p "$npm_prefix"
  echo "installing three@$three_version into $npm_prefix (once)"
  if ! timeout 300 npm install --prefix "$npm_prefix" --no-audit --no-fund --no-package-lock \
      "three@$three_version" >"$npm_prefix/install.log" 2>&1; then
    echo "SKIP: npm install three@$three_version failed (offline?), see $npm_prefix/install.log"
    exit 77
  fi
fi
here=$(dirname "$0")
rm -rf "$work_dir"
mkdir -p "$work_dir"
"$@" "$work_dir" || { echo "FAIL: the writer failed"; exit 1; }
exec node "$here/bvh_threejs_check.mjs" "$npm_prefix" "$work_dir"
