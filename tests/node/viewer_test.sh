#!/bin/sh
# e2e/mocap_view_screenshot_test: mocap-view's page of e2e/mocap_export_test's result in headless
# Chromium (tests/node/viewer_check.mjs): the screenshot shows the body. Skips (77) without
# /usr/bin/chromium, node, npm or a reachable registry.
# Usage: viewer_test.sh NPM_PREFIX EXPORT_TEST_DIR MOCAP_VIEW WORK_DIR
set -u
prefix=$1
dir=$2
view=$3
work=$4
here=$(dirname "$0")
chromium=${MOCAP_CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$chromium" ]; then
  echo "SKIP: $chromium is not installed (Debian: apt-get install chromium)"
  exit 77
fi
sh "$here/npm_install.sh" "$prefix" three@0.160.0 playwright-core@1.66.1 pngjs@7.0.0 || exit $?
[ -f "$dir/r/joints.csv" ] || { echo "FAIL: run e2e/mocap_export_test first"; exit 1; }
rm -rf "$work"
mkdir -p "$work"
three="$prefix/node_modules/three/build/three.module.min.js"
"$view" "$dir/r" --out "$work/view.html" --truth "$dir/seq" --three "$three" || exit 1
node "$here/viewer_check.mjs" "$prefix" "$chromium" "$work/view.html" "$work/view.png" 2 || exit 1
# The check must be able to fail: a page without the body is caught.
"$view" "$dir/r" --out "$work/skeleton.html" --body none --rig none --three "$three" || exit 1
if node "$here/viewer_check.mjs" "$prefix" "$chromium" "$work/skeleton.html" "$work/skeleton.png" 0 \
    >"$work/negative.log" 2>&1; then
  echo "FAIL: a page without the body passed the check"; exit 1
fi
echo "negative control: a page without the body is caught"
