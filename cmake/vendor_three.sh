#!/bin/sh
# Vendors three.js's ES module build from npm into the build tree for mocap-view
# (docs/outputs.md, "Viewer"): DEST/three.module.min.js and DEST/three.LICENSE. Runs at build time;
# quiet once the file is there. Never fails the build: without node / npm / a registry it says so
# once (a stamp file) and mocap-view then asks for --three.
# Usage: vendor_three.sh NPM_PREFIX VERSION DEST
set -u
prefix=$1
version=$2
dest=$3
file="$dest/three.module.min.js"
stamp="$dest/three.version"
[ -f "$file" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$version" ] && exit 0
[ -f "$dest/three.unavailable" ] && exit 0
mkdir -p "$dest"
source_file="$prefix/node_modules/three/build/three.module.min.js"
if [ ! -f "$source_file" ] || [ "$(node -e "console.log(require('$prefix/node_modules/three/package.json').version)" 2>/dev/null)" != "$version" ]; then
  if ! command -v npm >/dev/null 2>&1 ||
     ! timeout 300 npm install --prefix "$prefix" --no-audit --no-fund --no-save "three@$version" \
         >"$dest/npm-install.log" 2>&1; then
    echo "mocap-view: could not fetch three@$version from npm (see $dest/npm-install.log);" \
         "mocap-view needs --three FILE until you remove $dest/three.unavailable and rebuild"
    touch "$dest/three.unavailable"
    exit 0
  fi
fi
cp "$source_file" "$file.tmp" && mv "$file.tmp" "$file"
cp "$prefix/node_modules/three/LICENSE" "$dest/three.LICENSE" 2>/dev/null
echo "$version" > "$stamp"
echo "mocap-view: vendored three@$version into $dest"
