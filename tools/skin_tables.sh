#!/usr/bin/env bash
# Prints the skin-quality tables of docs/jld.md as Markdown: `handfactory check --mesh --format json`
# on the pose scripts below, for each DEFORM mode in MODES and each DETAIL in DETAILS, one table per
# pose, frame and DETAIL with a row per joint region (self-intersecting triangle pairs, volume
# change against rest and the share of triangles with a minimum angle under 20 degrees, per mode),
# then the shading normals' lean from the facets over the whole skin, per mode and for the rest mesh.
#
#   tools/skin_tables.sh                      # MODES="JLD DQS LBS" DETAILS="3 6"
#   MODES="JLD LBS" DETAILS=3 tools/skin_tables.sh
#
# A mode the build does not know (its run fails) is left out with a note; so is a missing script.
# SCRIPTS_FROM=folder: take a pose script from there when that folder has one of the same file name
# (a draft of a script not yet in the tree). Needs a built build/ (tools/setup.sh) and python3;
# HF=path/to/handfactory to use another build.
set -euo pipefail
cd "$(dirname "$0")/.."
hf=${HF:-build/src/app/handfactory}
modes=${MODES:-JLD DQS LBS}
details=${DETAILS:-3 6}
[ -x "$hf" ] || { echo "skin_tables.sh: no $hf: build it first (cmake --build build --target handfactory)" >&2; exit 1; }
work=$(mktemp -d)
copy=
trap 'rm -rf "$work"; [ -z "$copy" ] || rm -f "$copy"' EXIT

# pose | script | frames | regions (labels as check --mesh names them; "joints": every joint region,
# "fingers": the five fingers whole and their knuckles)
poses=(
  "closed fist|scripts/fist.hf|19|joints"
  "elbow flexion 90 (frame 1), 120 (frame 2)|docs/scripts/closeup_elbow.hf|1,2|shoulder,elbow,wrist"
  "wrist flexion 80|docs/scripts/closeup_wrist.hf|1|wrist,thumb CMC,index MCP,middle MCP,ring MCP,pinky MCP"
  "thumb pivot -35|docs/scripts/closeup_thumb_web.hf|1|wrist,thumb CMC,thumb MCP,thumb IP,index MCP"
  "all fingers flexed 90 (frame 1), 110 (frame 2)|docs/scripts/skin_fingers.hf|1,2|fingers"
)

for pose in "${poses[@]}"; do
  IFS='|' read -r title script frames regions <<<"$pose"
  if [ -n "${SCRIPTS_FROM:-}" ] && [ -f "$SCRIPTS_FROM/$(basename "$script")" ]; then script="$SCRIPTS_FROM/$(basename "$script")"; fi
  if [ ! -f "$script" ]; then
    echo "> $title: $script is not in this tree: skipped."
    echo
    continue
  fi
  name=$(basename "$script" .hf)
  for detail in $details; do
    # The copy sits beside the original, so that paths relative to the script still resolve.
    copy="$(dirname "$script")/.skin_tables.$$.$name.$detail.hf"
    sed -e "s/^HAND RIGHT DEFAULT\( DETAIL [0-9.]*\)\?$/HAND RIGHT DEFAULT DETAIL $detail/" "$script" > "$copy"
    ran=()
    for mode in $modes; do
      if "$hf" check --mesh "$copy" --frames "$frames" --deform "$mode" --format json > "$work/$name.$detail.$mode.json" 2> "$work/err"; then
        ran+=("$mode=$work/$name.$detail.$mode.json")
      else
        echo "> $title, DETAIL $detail: DEFORM $mode failed, left out: $(grep -m1 error "$work/err" || head -n1 "$work/err")"
        echo
      fi
    done
    rm -f "$copy"
    copy=
    [ ${#ran[@]} -gt 0 ] || continue
    python3 - "$title" "$script" "$detail" "$regions" "${ran[@]}" <<'PY'
import json, sys

title, script, detail, wanted = sys.argv[1:5]
runs = [arg.split("=", 1) for arg in sys.argv[5:]]
docs = {mode: json.load(open(path)) for mode, path in runs}
modes = [mode for mode, _ in runs]
first = docs[modes[0]]

def keep(region):
    if region["kind"] == "skin":
        return True
    if wanted == "joints":
        return region["kind"] == "joint"
    if wanted == "fingers":
        return region["kind"] == "finger" or region["label"].split()[0] in ("thumb", "index", "middle", "ring", "pinky")
    return region["label"] in wanted.split(",")

for f, frame in enumerate(first["frames"]):
    hand = frame["hands"][0]
    print(f"**{title}**, frame {frame['frame']}, DETAIL {detail} ({script}; {hand['triangles']} triangles)")
    print()
    head = ["region"] + [f"pairs {m}" for m in modes] + [f"volume {m}" for m in modes] + [f"< 20° {m}" for m in modes]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r, region in enumerate(hand["regions"]):
        if not keep(region):
            continue
        cells = [region["label"]]
        measured = [docs[m]["frames"][f]["hands"][0]["regions"][r] for m in modes]
        cells += [str(x["intersecting_pairs"]) for x in measured]
        cells += [f"{100 * x['volume_change']:+.1f} %" for x in measured]
        cells += [f"{100 * x['sliver_share']:.1f} %" for x in measured]
        print("| " + " | ".join(cells) + " |")
    print()
    # The shading normals' lean from the facets over the whole skin (degrees), and the rest mesh's
    # own normals (the exact surface normals of the default hand) against its facets.
    lean = lambda n: f"{n['median']:.2f} / {n['p95']:.2f} / {n['p99']:.2f} / {n['max']:.1f}"
    rows = [("rest mesh, own normals", first["rest"][0]["regions"][-1]["normal_deviation"])]
    rows += [(m, docs[m]["frames"][f]["hands"][0]["regions"][-1]["normal_deviation"]) for m in modes]
    print("| whole skin | normal lean median / p95 / p99 / max (degrees) |")
    print("|---|---|")
    for what, n in rows:
        print(f"| {what} | {lean(n)} |")
    print()
PY
  done
done
