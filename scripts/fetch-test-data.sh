#!/usr/bin/env bash
# Unpacks real test images from Debian packages into DIR without installing
# the packages or their dependencies (apt-get download + dpkg -x). Nothing of
# it is committed. Idempotent; if the archive cannot be reached the tests that
# need these images report themselves skipped.
set -uo pipefail
dir=${1:?usage: fetch-test-data.sh DIR}
mkdir -p "$dir"
cd "$dir" || exit 1
packages=(insighttoolkit5-examples python3-skimage opencv-doc)
need=()
for p in "${packages[@]}"; do [[ -f ".$p.done" ]] || need+=("$p"); done
((${#need[@]})) || exit 0
if ! apt-get download "${need[@]}" >download.log 2>&1; then
  apt-get update -q >>download.log 2>&1 || true
  apt-get download "${need[@]}" >>download.log 2>&1 || { echo "fetch-test-data: could not download ${need[*]} (see $dir/download.log); real-image tests will skip"; exit 0; }
fi
for p in "${need[@]}"; do
  deb=$(ls -1 "${p}"_*.deb 2>/dev/null | head -n1)
  [[ -n $deb ]] && dpkg -x "$deb" root && rm -f "$deb" && touch ".$p.done"
done
exit 0
