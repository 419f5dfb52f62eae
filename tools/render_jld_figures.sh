#!/usr/bin/env bash
# Renders the side-by-side figures of docs/jld.md: docs/scripts/jld_finger.hf, jld_fist.hf and
# webxr_finger.hf and webxr_fist.hf (the WebXR asset; its LBS uses the file's own weights), four frames each (0, 45, 90,
# 110 degrees), with DEFORM JLD, LBS and RIGID, one row per mode, into docs/images/<name>.png.
# Needs a built build/ (tools/setup.sh demo).
set -euo pipefail
cd "$(dirname "$0")/.."
hf=build/src/app/handfactory
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for figure in jld_finger jld_fist webxr_finger webxr_fist; do
  rows=()
  for mode in JLD LBS RIGID; do
    # The copies live elsewhere: a HAND file named relative to docs/scripts/ is made absolute.
    sed -e "s/^DEFORM JLD$/DEFORM $mode/" -e "s|^HAND \([A-Z]*\) \.\./\.\./|HAND \1 $PWD/|" "docs/scripts/$figure.hf" > "$work/$figure.$mode.hf"
    "$hf" render "$work/$figure.$mode.hf" -o "$work/$figure.$mode.####.png" --quiet 2>/dev/null
    rows+=("$work/$figure.$mode.0001.png" "$work/$figure.$mode.0002.png" "$work/$figure.$mode.0003.png" "$work/$figure.$mode.0004.png")
  done
  oiiotool "${rows[@]}" --mosaic:pad=4 4x3 -o "docs/images/$figure.png"
  echo "docs/images/$figure.png"
done
