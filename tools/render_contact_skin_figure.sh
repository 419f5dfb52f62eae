#!/usr/bin/env bash
# Renders the close-up of docs/grasping.md, "Contact-aware skin": docs/scripts/closeup_contact_skin.hf
# (the fingertip pads pressed into a held ball, seen along the ball's surface) with CONTACT_SKIN ON
# and OFF side by side, each labelled, into docs/images/contact_skin.png.
#   tools/render_contact_skin_figure.sh
# The script has exactly one "CONTACT_SKIN ON" line, which the OFF render replaces. Needs a built
# build/ (tools/setup.sh demo).
set -euo pipefail
cd "$(dirname "$0")/.."
hf=build/src/app/handfactory
script=docs/scripts/closeup_contact_skin.hf
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
tiles=()
for state in ON OFF; do
  sed -e "s/^CONTACT_SKIN ON$/CONTACT_SKIN $state/" "$script" > "$work/$state.hf"
  "$hf" render "$work/$state.hf" -o "$work/$state.####.png" --quiet 2>/dev/null
  for frame in "$work/$state".*.png; do
    # The state in the corner (left unlabelled where oiiotool finds no font: FONT names one).
    oiiotool "$frame" --text:x=12:y=34:size=26:color=1,1,1:font="${FONT:-DejaVuSans}" "CONTACT_SKIN $state" -o "$frame.labelled.png" 2>/dev/null &&
      mv "$frame.labelled.png" "$frame" || echo "note: $frame left unlabelled (no font)" >&2
  done
done
frames=0
for on in "$work"/ON.*.png; do  # one row per frame (the script's FRAMES), ON then OFF
  tiles+=("$on" "${on/\/ON./\/OFF.}")
  frames=$((frames + 1))
done
oiiotool "${tiles[@]}" --mosaic:pad=4 "2x$frames" -o docs/images/contact_skin.png
echo docs/images/contact_skin.png
