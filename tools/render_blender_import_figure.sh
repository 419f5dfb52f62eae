#!/usr/bin/env bash
# Renders docs/images/interop_blender.png: scripts/grasp_apple.hf exported with `handfactory export`,
# imported into Blender 3.4 (Debian's `blender` package, with python3-numpy) from the command line and
# rendered there with the Workbench engine through the shot's camera at frame 120, beside
# handfactory's own render of the same frame. Needs a built build/ (tools/setup.sh demo) and blender.
set -euo pipefail
cd "$(dirname "$0")/.."
hf=build/src/app/handfactory
frame=${FRAME:-120}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$hf" export scripts/grasp_apple.hf -o "$work/shot.glb" --frames "$frame" --quiet
"$hf" render scripts/grasp_apple.hf --frames "$frame" --resolution 640x360 --format png -o "$work/hf.####.png" --quiet
cat > "$work/import.py" <<PY
import numpy, bpy
# Debian 12's Blender 3.4.1 glTF importer still uses np.bool, which its numpy 1.24 removed.
if not hasattr(numpy, "bool"): numpy.bool = bool
for o in list(bpy.data.objects): bpy.data.objects.remove(o)
scene = bpy.context.scene
scene.render.fps = 24  # the script's FPS, before the import (seconds become frames at this rate)
bpy.ops.import_scene.gltf(filepath="$work/shot.glb")
scene.camera = bpy.data.objects["CAMERA"]
scene.render.resolution_x, scene.render.resolution_y = 640, 360
scene.render.engine = "BLENDER_WORKBENCH"
scene.frame_set($frame)
scene.render.filepath = "$work/blender.png"
bpy.ops.render.render(write_still=True)
PY
blender -b --factory-startup --python "$work/import.py" > "$work/blender.log" 2>&1 || { cat "$work/blender.log" >&2; exit 1; }
label() { oiiotool "$1" --text:x=12:y=30:size=22:color=1,1,1:font="${FONT:-DejaVuSans}" "$2" -o "$1" 2>/dev/null || true; }
frameFile=$(printf "$work/hf.%04d.png" "$frame")
label "$frameFile" "handfactory render"
label "$work/blender.png" "Blender 3.4, imported .glb (Workbench)"
oiiotool "$frameFile" --ch R,G,B "$work/blender.png" --ch R,G,B --mosaic 2x1 -o docs/images/interop_blender.png
echo docs/images/interop_blender.png
