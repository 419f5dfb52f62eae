#!/usr/bin/env bash
# Renders the skin close-ups of docs/jld.md: docs/scripts/closeup_elbow.hf (4 frames: elbow 90 and
# 120 from the inner side, then from behind), closeup_wrist.hf (1), closeup_fist.hf (2: back, palm)
# closeup_thumb_web.hf (1) and closeup_thumb_web_near.hf (2: the web from the back, from below), each with every deformation mode in MODES side by side: one row per
# frame (view), one column per mode, labelled with the mode, into docs/images/skin_<name>.png.
#   MODES="JLD DQS LBS" (the default) tools/render_skin_figures.sh [name...]
# Each script has exactly one "HAND ... DETAIL d" and one "DEFORM JLD" line; DETAIL=d renders at
# another level of detail (default: the scripts' 3). Needs a built build/ (tools/setup.sh demo).
set -euo pipefail
cd "$(dirname "$0")/.."
hf=build/src/app/handfactory
modes=(${MODES:-JLD DQS LBS})
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(elbow wrist fist thumb_web thumb_web_near)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for name in "${names[@]}"; do
  script="docs/scripts/closeup_$name.hf"
  [ -f "$script" ] || { echo "no $script" >&2; exit 2; }
  for mode in "${modes[@]}"; do
    sed -e "s/^DEFORM JLD$/DEFORM $mode/" \
        -e "${DETAIL:+s/^\(HAND RIGHT DEFAULT DETAIL\) [0-9.]*$/\1 $DETAIL/}" "$script" > "$work/$name.$mode.hf"
    "$hf" render "$work/$name.$mode.hf" -o "$work/$name.$mode.####.png" --quiet 2>/dev/null
    # The mode's name in the corner of each of its frames (left unlabelled where oiiotool finds no
    # font: FONT names one, default DejaVuSans).
    for frame in "$work/$name.$mode".*.png; do
      oiiotool "$frame" --text:x=12:y=34:size=26:color=1,1,1:font="${FONT:-DejaVuSans}" "$mode" -o "$frame.labelled.png" 2>/dev/null &&
        mv "$frame.labelled.png" "$frame" || echo "note: $frame left unlabelled (no font)" >&2
    done
  done
  frames=$(ls "$work/$name.${modes[0]}".*.png | wc -l)
  tiles=()
  for ((f = 1; f <= frames; ++f)); do
    for mode in "${modes[@]}"; do tiles+=("$(printf '%s/%s.%s.%04d.png' "$work" "$name" "$mode" "$f")"); done
  done
  oiiotool "${tiles[@]}" --mosaic:pad=4 "${#modes[@]}x$frames" -o "docs/images/skin_$name.png"
  echo "docs/images/skin_$name.png"
done
