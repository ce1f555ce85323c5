#!/bin/sh
# Installs pinned npm packages into a prefix once (reused by later runs); used by the node-based
# checks of our outputs. Exits 77 (ctest SKIP) when node or npm are missing or the registry is
# unreachable, 0 when every package is there.
# Usage: npm_install.sh PREFIX NAME@VERSION...
set -u
prefix=$1
shift
if ! command -v node >/dev/null 2>&1; then
  echo "SKIP: node is not installed"
  exit 77
fi
missing=""
for package in "$@"; do
  name=${package%@*}
  version=${package##*@}
  installed=$(node -e "try{console.log(require('$prefix/node_modules/$name/package.json').version)}catch(e){}" 2>/dev/null)
  [ "$installed" = "$version" ] || missing="$missing $package"
done
[ -z "$missing" ] && exit 0
if ! command -v npm >/dev/null 2>&1; then
  echo "SKIP: npm is not installed (needed once to fetch$missing)"
  exit 77
fi
mkdir -p "$prefix"
echo "installing$missing into $prefix (once)"
# Everything the prefix should hold, so npm does not prune what an earlier run installed.
if ! timeout 600 npm install --prefix "$prefix" --no-audit --no-fund --no-save "$@" \
    >"$prefix/install.log" 2>&1; then
  echo "SKIP: npm install$missing failed (offline?), see $prefix/install.log"
  exit 77
fi
exit 0
