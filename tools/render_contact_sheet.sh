#!/usr/bin/env bash
# Renders the contact sheet and the AOV sheet of docs/rendering.md into docs/images/:
#   rendering_contact_sheet.png  six production frames (3 x 2), 480x270, each script's own SAMPLES
#   rendering_aovs.png           one EXR of grasp_apple.hf shown channel by channel: RGB, N (as
#                                0.5 + 0.5 N), albedo, Z (near bright) and id (a shade per object)
# Needs a built build/ (tools/setup.sh demo) and oiiotool (openimageio-tools).
set -euo pipefail
cd "$(dirname "$0")/.."
hf=build/src/app/handfactory
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
shots=("materials 24" "lights 48" "grasp_apple 112" "grasp_glass 150" "fist 32" "webxr_hand 22")
tiles=()
for shot in "${shots[@]}"; do
  read -r name frame <<< "$shot"
  "$hf" render "scripts/$name.hf" --frames "$frame" --resolution 480x270 -o "$work/$name.####.png" --quiet
  tiles+=("$(printf '%s/%s.%04d.png' "$work" "$name" "$frame")")
done
oiiotool "${tiles[@]}" --mosaic:pad=4 3x2 -o docs/images/rendering_contact_sheet.png
echo docs/images/rendering_contact_sheet.png

"$hf" render scripts/grasp_apple.hf --frames 112 --resolution 480x270 -o "$work/aov.####.exr" --quiet
exr="$work/aov.0112.exr"
oiiotool "$exr" --ch R,G,B --colorconvert linear sRGB -o "$work/rgb.png"
oiiotool "$exr" --ch N.x,N.y,N.z --mulc 0.5 --addc 0.5 --chnames R,G,B -o "$work/n.png"
oiiotool "$exr" --ch albedo.R,albedo.G,albedo.B --chnames R,G,B --colorconvert linear sRGB -o "$work/albedo.png"
# Z: 0.6 m in front of the camera white, 1.4 m black; the background (+inf) black.
oiiotool "$exr" --ch Z --subc 0.6 --mulc -1.25 --addc 1 --clamp:min=0:max=1 --ch 0,0,0 --chnames R,G,B -o "$work/z.png"
# id: each object its own shade (ids 1..4 in this shot: table, apple, skin, nails).
oiiotool "$exr" --ch id,id,id --chnames R,G,B --mulc 0.24,0.2,0.12 --clamp:min=0:max=1 -o "$work/id.png"
oiiotool "$work/rgb.png" "$work/n.png" "$work/albedo.png" "$work/z.png" "$work/id.png" --mosaic:pad=4 5x1 -o docs/images/rendering_aovs.png
echo docs/images/rendering_aovs.png
