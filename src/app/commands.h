// The CLI's subcommands as functions, so tests can run them in-process. Each returns the process
// exit status and prints its own messages (diagnostics to stderr).
#pragma once

#include "core/limits.h"

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace hf::shot {
class Shot;
struct LoadedShot;
}  // namespace hf::shot

namespace hf::app {

// Exit statuses shared by the subcommands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;     // bad script, asset, option value or a failed frame
inline constexpr int kExitUsage = 2;       // bad command line
inline constexpr int kExitInterrupted = 130;

struct RenderOptions {
  std::string script;
  std::string output;       // -o; empty: OUTPUT from the script, else frames/<script name>.####
  std::string frames;       // --frames; empty: FRAMES from the script, else first to last key
  int frameSample = 0;      // --frame-sample N: N frames spread evenly over the frames (0: all)
  int threads = 0;          // 0: all cores
  int samples = 0;          // --spp; 0: SAMPLES from the script
  std::string resolution;   // --resolution WxH; empty: RESOLUTION from the script
  std::string formats;      // --format exr,png; empty: from the pattern's extension
  bool skipExisting = false;
  std::string chunk;        // --chunk i/n; empty: the Slurm array task's chunk, else every frame
  std::string record;       // --record FILE: append a JSON line per frame (see app/farm.h)
  bool listMissing = false; // --list-missing: print the frames whose files are not all on disk, render nothing
  bool quiet = false;
  int packetWidth = 16;
  std::string view = "shaded";  // shaded, wireframe or skeleton
  std::string aovs = "default"; // --aov: none, or a comma list of default (Z,N,P,albedo), all, Z, N, P, albedo, id, crypto (EXR only)
  ResourceLimits limits;    // --limit NAME=VALUE (core/limits.h)
};
// --aov's value as render::Aov bits, or nullopt (with `error` set) for a bad list.
std::optional<unsigned> parseAovList(const std::string& text, std::string* error);
int runRender(const RenderOptions& options);

struct CheckOptions {
  std::string script;
  bool contacts = false;      // --contacts: report penetrations (both ways) and fingertip distances
  bool everyFrame = false;    // --every-frame: at every frame, not only at the keyframes
  double maxDepth = -1;       // --max-depth mm: fail (exit 1) when any pair is deeper; < 0: no limit
  bool vertices = false;      // --vertices: list every penetrating vertex with its depth
  bool strict = false;        // --strict: fail (exit 1) when an AUTO_* solve ends off its facet
  bool mesh = false;          // --mesh: measure the hands' skin per joint region (reportMesh)
  std::string frames;         // --frames LIST (with --mesh; frame_list.h); empty: the keyframes, or --every-frame
  std::string deform;         // --deform MODE (with --mesh): a DEFORM mode instead of the script's; empty: the script's
  std::string format = "text";  // --format (with --mesh or --contacts, not both): text or json
  ResourceLimits limits;    // --limit NAME=VALUE (core/limits.h)
};
// Exit 0 when the script, its assets and its AUTO_* solves have no error (and, --strict, no solve
// ends off its facet), else 1. With --contacts, the report is printed whenever the script itself
// resolves: an asset or an AUTO_* that fails is an error, and the rest is still reported.
int runCheck(const CheckOptions& options);
// check's report of the imported animation clips (ANIMATION): per clip its span in the shot, per
// joint it drives the largest projection residual (degrees) and the frames past its limits.
void reportClips(const shot::Shot& shot, std::FILE* out);
// check --contacts: what each AUTO_* solved (and which did not), then per keyframe (or frame)
// penetration both ways (each hand's skin and nails in each object, each object in the skin and the
// nails, each object in each other) with its depth, per fingertip and per bone the nearest facet of
// every object within 10 cm, per held object its contacts and force-closure quality (printGrasps,
// grasp_report.h), and a summary. Exit 0, or 1 past --max-depth. With format json, the grasps per
// frame as one JSON document instead (reportContactsJson).
int reportContacts(shot::Shot& shot, const CheckOptions& options);
// The frames check --contacts and --mesh look at, as (frame, key): each keyframe's (its key time
// rounded to the nearest frame, within the shot's range; the first frame when there is none), or
// with `everyFrame` every frame of the range (key -1).
std::vector<std::pair<int, int>> checkFrames(const shot::Shot& shot, bool everyFrame);
// check --mesh: per frame (--frames, else checkFrames) and per hand, per joint region and for the
// whole skin, self-intersecting triangle pairs, volume against rest, triangle shape and the shading
// normals' lean from the surface (shot/skin_inspection.h), as a text table or JSON (docs/cli.md).
// The rest mesh first, and the mode measured (the shot's DEFORM). Exit 0; 1 when the script has
// no hand.
int reportMesh(shot::Shot& shot, const CheckOptions& options);
// check --mesh's loading: the script as loadScript reads it, with --deform's mode (resolved by the
// script's own DEFORM command) in place of the script's DEFORM. Checks --frames and --deform first:
// kExitUsage, `loaded` null, for a bad one (the message printed). Otherwise kExitOk with `loaded`
// set as shot::loadShot sets it (its shot null when the script has errors).
int loadMeshShot(const CheckOptions& options, std::unique_ptr<shot::LoadedShot>& loaded);
// check --strict: 1 (with a message naming how many) when a solve of the shot ends off its facet
// (grasp::ContactResult::offFacet), else 0.
int strictContactStatus(const shot::Shot& shot, const CheckOptions& options);

struct FacetsOptions {
  std::string script;
  std::string object;            // an OBJECT's name (case-insensitive)
  int frame = -1;                // where the object is at that frame; -1: the script's first frame
  std::string format = "table";  // table or json
  ResourceLimits limits;    // --limit NAME=VALUE (core/limits.h)
};
// handfactory facets: one object's facets (number, centre, unit normal, area) in the world at a
// frame. Exit 0; 1 for a script with errors, an unknown object or one that failed to load.
int runFacets(const FacetsOptions& options);

struct PoseOptions {
  std::string script;
  int frame = 0;
  std::string joint;            // a joint, a parameter or a group prefix; empty: everything
  std::string format = "table"; // table or json
  ResourceLimits limits;    // --limit NAME=VALUE (core/limits.h)
};
int runPose(const PoseOptions& options);

struct LandmarksOptions {
  std::string side = "RIGHT";      // LEFT or RIGHT (upper-case)
  double detailMillimetres = 3.0;  // --detail: the hand's level of detail as the script's
                                   // `HAND side DEFAULT DETAIL mm`, 0.5 .. 20 (the numbers depend on it)
  std::string script;              // --script: that script's hand, posed at --frame (positions in the world)
  int frame = -1;                  // --frame: with --script; -1: the first frame
  ResourceLimits limits;    // --limit NAME=VALUE (core/limits.h)
};
int runLandmarks(const LandmarksOptions& options);

struct ExportOptions {
  std::string script;
  std::string output;       // -o: the .glb to write (required); written whole or not at all
  std::string frames;       // --frames LIST (frame_list.h); empty: the shot's first to last frame
  bool quiet = false;       // -q: print errors only
  ResourceLimits limits;    // --limit NAME=VALUE (core/limits.h)
};
// handfactory export: the shot as one glTF binary (export/gltf_export.h): the hands as morph
// targets (one per frame), objects, camera and lights, materials. Exit 0; 2 for a bad --frames or
// no -o; 1 for a script with errors or an output that cannot be written (left as it was).
int runExport(const ExportOptions& options);

struct DiffOptions {
  std::string a, b;
  float fail = 1e-6f, failPercent = 0, warn = 1e-6f, warnPercent = 0, hardFail = -1;  // hardFail < 0: none
  std::string diffOut;
  float scale = 20;
  bool quiet = false;
};
int runDiff(const DiffOptions& options);

struct MovieOptions {
  std::string pattern;      // the frames: "frames/demo.####.png" or .exr (app/frame_sequence.h)
  std::string output;       // the MP4 to write
  double fps = 0;           // --fps; 0: the frames' script FPS (their EXRs' framesPerSecond), else 24
  bool burnIn = false;      // --burn-in: the frame number drawn at the bottom left of each frame
  std::string frames;       // --frames LIST; empty: every frame from the first to the last on disk
  bool quiet = false;       // -q: errors only
};
// handfactory movie: the frames as an H.264 MP4 (yuv420p, even dimensions: an odd width or height
// gains a copy of its last column or row; faststart), encoded by the ffmpeg program (found on
// PATH) from raw RGB frames on a pipe, into a hidden temporary renamed over `output` at the end.
// Exit 0; 1 when no frame matches, one is missing (the first named), unreadable or of another
// size, ffmpeg or the font is missing, or the output cannot be written (nothing left behind); 2
// for a bad --fps or --frames.
int runMovie(const MovieOptions& options);
// An ffmpeg frame rate for `fps`: "24" for whole rates, "24000/1001" for NTSC's 23.976, 29.97,
// 59.94 (within 0.0005 of n * 1000 / 1001), else thousandths ("12500/1000").
std::string frameRateText(double fps);

struct ContactSheetOptions {
  std::string pattern;      // the frames, as MovieOptions::pattern
  std::string output;       // the image to write; its extension names the format (.png, .jpg, ...)
  int columns = 0;          // --columns; 0: as many as frames, 8 at most
  int width = 256;          // --width: each tile's width in pixels (its height keeps the frames' aspect)
  std::string frames;       // --frames LIST; empty: every frame from the first to the last on disk
  bool quiet = false;
};
// A contact sheet's geometry (all in pixels): tiles of tileWidth x tileHeight in `columns` x
// `rows`, each with a label band of labelHeight under it (the frame number, centred, font size
// labelSize), `margin` around and between the cells, on a dark grey ground.
struct ContactSheetLayout {
  int columns = 0, rows = 0;
  int tileWidth = 0, tileHeight = 0;
  int labelSize = 0, labelHeight = 0;
  int margin = 0;
  int width = 0, height = 0;  // the sheet's
  // The top-left corner of tile `index` (row by row).
  int tileX(int index) const { return margin + (index % columns) * (tileWidth + margin); }
  int tileY(int index) const { return margin + (index / columns) * (tileHeight + labelHeight + margin); }
};
// For `count` frames of frameWidth x frameHeight: tileHeight = round(tileWidth * frameHeight /
// frameWidth) (1 at least), labelSize = tileWidth / 10 within 10 to 32, labelHeight = labelSize * 3 / 2
// + 4, margin = tileWidth / 32 (4 at least); columns 0 means min(count, 8).
ContactSheetLayout contactSheetLayout(int count, int columns, int frameWidth, int frameHeight, int tileWidth);
// handfactory contact-sheet: the frames resized into a grid (contactSheetLayout), each with its
// number under it, written atomically. Exit codes as runMovie's (2 also for --columns or --width
// out of range).
int runContactSheet(const ContactSheetOptions& options);

// SIGINT/SIGTERM handling (app/interrupt.h): exit 130 at once, or, inside a render's frame loop,
// a request to stop after the frame being written.
void installInterruptHandlers();
bool interruptRequested();

}  // namespace hf::app
