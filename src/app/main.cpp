// handfactory: scripted hand animation, rendered to film frames.
#include "app/cli_checks.h"
#include "app/commands.h"
#include "app/farm.h"
#include "app/interrupt.h"

#include <CLI/CLI.hpp>

#include <cctype>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <optional>
#include <system_error>

namespace {
using namespace hf::app;
using hf::app::cli::finiteNumber;

// `render`: the options of RenderOptions (app/commands.h).
CLI::App* addRenderCommand(CLI::App& cli, RenderOptions& render) {
  CLI::App* renderCmd = cli.add_subcommand("render", "Render a script's frames to EXR and/or PNG files");
  renderCmd->add_option("script", render.script, "The .hf script")->required();
  renderCmd->add_option("-o,--output", render.output, "Output pattern, '#' runs = zero-padded frame number (default: OUTPUT, else frames/<script>.####)");
  renderCmd->add_option("--frames", render.frames, "Frames to render: 12, 1-100, 1-100x2, comma lists (default: FRAMES, else first to last key)");
  renderCmd->add_option("--frame-sample", render.frameSample, "Render only N frames spread evenly over the frames (a quick look; golden tests)")->check(CLI::Range(1, 1000000));
  renderCmd->add_option("--threads", render.threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 1024));
  renderCmd->add_option("--spp", render.samples, "Samples per pixel (default: SAMPLES, else 16)")->check(CLI::Range(1, 4096));
  renderCmd->add_option("--resolution", render.resolution, "Image size WIDTHxHEIGHT (default: RESOLUTION, else 1920x1080)");
  renderCmd->add_option("--format", render.formats, "Output formats: exr, png or exr,png (default: the pattern's extension, else both)");
  renderCmd->add_flag("--skip-existing", render.skipExisting, "Skip frames whose files all exist (resume an interrupted render)");
  renderCmd->add_option("--chunk", render.chunk,
                        "Render only the i-th of n contiguous, balanced slices of the frames, i/n (1-based; default inside a Slurm array "
                        "task: the task's own, from SLURM_ARRAY_TASK_ID and the array's size)");
  renderCmd->add_option("--record", render.record,
                        "Append one JSON line per frame to this file (frame, status, files with size and SHA-256, seconds, host, job, "
                        "task); safe for many tasks at once");
  renderCmd->add_flag("--list-missing", render.listMissing,
                      "Render nothing: print the frames (of the chunk) whose files are not all on disk; exit 0 when none, 1 otherwise");
  renderCmd->add_flag("-q,--quiet", render.quiet, "Print errors only");
  renderCmd->add_option("--view", render.view, "shaded; wireframe (mesh edges over the shading); skeleton (the actor as segments and joints)")
      ->check(CLI::IsMember({"shaded", "wireframe", "skeleton"}));
  renderCmd->add_option("--aov", render.aovs,
                        "EXR channels besides RGBA: none, or a comma list of default (Z,N,P,albedo), all (the default set and id), Z, N, P, albedo, id, crypto "
                        "(Cryptomatte's object, material and asset layers)")
      ->default_str("default");
  renderCmd->add_option("--packet", render.packetWidth, "Rays per Embree packet (4, 8 or 16)")->check(CLI::IsMember({4, 8, 16}));
  return renderCmd;
}

// `check`: CheckOptions.
CLI::App* addCheckCommand(CLI::App& cli, CheckOptions& check) {
  CLI::App* checkCmd = cli.add_subcommand("check", "Report every error and warning in a script (exit 0 when clean, 1 otherwise)");
  checkCmd->add_option("script", check.script, "The .hf script")->required();
  checkCmd->add_flag("--contacts", check.contacts,
                     "Also report, at each keyframe, what each AUTO_* solved, penetration both ways (the hand's vertices inside each "
                     "object, each object inside the hand, objects inside each other, with depths), each fingertip's and bone's "
                     "nearest facet of every object within 10 cm, and per held object the hand's contacts (per phalanx) and their "
                     "force-closure quality (with --format json: the contacts and quality per frame)");
  CLI::Option* mesh = checkCmd->add_flag(
      "--mesh", check.mesh,
      "Also measure each hand's skin at each keyframe, per joint region (shoulder, elbow, wrist, every KNUCKLES1/2/3, each finger) and "
      "whole: self-intersecting triangle pairs, volume change against rest, the share of triangles with a minimum angle under 20 "
      "degrees, and the angle between shading and geometric normals (docs/cli.md)");
  CLI::Option* everyFrame = checkCmd->add_flag("--every-frame", check.everyFrame, "With --contacts or --mesh: at every frame, not only at the keyframes");
  checkCmd->add_option("--frames", check.frames, "With --mesh: these frames instead (12, 1-100, 1-100x2, comma lists)")->needs(mesh)->excludes(everyFrame);
  checkCmd->add_option("--deform", check.deform, "With --mesh: measure this DEFORM mode (JLD, LBS, RIGID, ...) instead of the script's")->needs(mesh);
  checkCmd->add_option("--format", check.format, "With --mesh or --contacts: text or json (default text)")->check(CLI::IsMember({"text", "json"}));
  checkCmd->add_flag("--vertices", check.vertices, "With --contacts: list every hand vertex inside an object with its depth");
  checkCmd->add_option("--max-depth", check.maxDepth, "With --contacts: exit 1 when anything is deeper than this inside anything else (mm)")
      ->check(finiteNumber<double>())->check(CLI::NonNegativeNumber);
  checkCmd->add_flag("--strict", check.strict,
                     "Exit 1 when an AUTO_* solve ends off its facet: on the facet's plane but farther than |DIST| + EPS + 0.5 mm from "
                     "the facet itself (the warning at the command)");
  return checkCmd;
}

// `facets`: FacetsOptions.
CLI::App* addFacetsCommand(CLI::App& cli, FacetsOptions& facets) {
  CLI::App* facetsCmd = cli.add_subcommand("facets", "Print an object's facets (number, centre, unit normal, area) where the script puts it at a frame");
  facetsCmd->add_option("script", facets.script, "The .hf script")->required();
  facetsCmd->add_option("object", facets.object, "The OBJECT's name")->required();
  facetsCmd->add_option("--frame", facets.frame, "The frame (default: the script's first)")->check(CLI::NonNegativeNumber);
  facetsCmd->add_option("--format", facets.format, "table or json (default table)")->check(CLI::IsMember({"table", "json"}));
  return facetsCmd;
}

// `pose`: PoseOptions.
CLI::App* addPoseCommand(CLI::App& cli, PoseOptions& pose) {
  CLI::App* poseCmd = cli.add_subcommand("pose", "Print every parameter's value (joint angles, camera) and every object's place and holder at a frame");
  poseCmd->add_option("script", pose.script, "The .hf script")->required();
  poseCmd->add_option("--frame", pose.frame, "The frame (a keyframe or an in-between)")->required();
  poseCmd->add_option("--joint", pose.joint, "Only this joint, parameter or group (e.g. RIGHT.INDEX.KNUCKLES2, RIGHT.WRIST.FLEXION, CAMERA)");
  poseCmd->add_option("--format", pose.format, "table or json (default table)")->check(CLI::IsMember({"table", "json"}));
  return poseCmd;
}

// `landmarks`: LandmarksOptions, the side into `landmarkSide` (upper-cased after parsing).
CLI::App* addLandmarksCommand(CLI::App& cli, LandmarksOptions& landmarks, std::string& landmarkSide) {
  CLI::App* landmarksCmd = cli.add_subcommand("landmarks", "List the named vertices of a hand (pads, knuckles, tips: for AUTO_* commands); with --script, a glTF hand too");
  landmarksCmd->add_option("side", landmarkSide, "LEFT or RIGHT (default RIGHT)")
      ->transform(CLI::IsMember({"LEFT", "RIGHT"}, CLI::ignore_case));
  landmarksCmd->add_option("--detail", landmarks.detailMillimetres,
                           "The hand's level of detail in mm, as the script's HAND side DEFAULT DETAIL mm: 0.5 to 20 (default 3); the numbers depend on it")
      ->check(finiteNumber<double>())->check(CLI::Range(0.5, 20.0));
  landmarksCmd->add_option("--script", landmarks.script,
                           "Take the hand of this script (its DETAIL, or a glTF hand's fingertips) and print where the landmarks are at --frame, "
                           "in the world: for placing objects and AUTO_* targets");
  landmarksCmd->add_option("--frame", landmarks.frame, "With --script: the frame (default: the script's first)")->check(CLI::NonNegativeNumber);
  return landmarksCmd;
}

// `diff`: DiffOptions.
CLI::App* addDiffCommand(CLI::App& cli, DiffOptions& diff) {
  CLI::App* diffCmd = cli.add_subcommand("diff", "Compare two images as idiff does (exit 0 equal, 1 warning, 2 failure, 3 size/channel mismatch, 4 file error)");
  diffCmd->add_option("a", diff.a, "First image")->required();
  diffCmd->add_option("b", diff.b, "Second image")->required();
  diffCmd->add_option("--fail", diff.fail, "A pixel fails when any channel differs by more than this (default 1e-6)")->check(finiteNumber<float>())->check(CLI::NonNegativeNumber);
  diffCmd->add_option("--failpercent", diff.failPercent, "Allow this percentage of failing pixels (default 0)")->check(finiteNumber<float>())->check(CLI::Range(0.0f, 100.0f));
  diffCmd->add_option("--hardfail", diff.hardFail, "Fail if any pixel differs by more than this, whatever the percentage")->check(finiteNumber<float>())->check(CLI::NonNegativeNumber);
  diffCmd->add_option("--warn", diff.warn, "A pixel warns when any channel differs by more than this (default 1e-6)")->check(finiteNumber<float>())->check(CLI::NonNegativeNumber);
  diffCmd->add_option("--warnpercent", diff.warnPercent, "Allow this percentage of warning pixels (default 0)")->check(finiteNumber<float>())->check(CLI::Range(0.0f, 100.0f));
  diffCmd->add_option("--diff", diff.diffOut, "Write the difference, amplified by --scale, to this image when they differ");
  diffCmd->add_option("--scale", diff.scale, "Amplification of the --diff image (default 20)")->check(finiteNumber<float>())->check(CLI::PositiveNumber);
  diffCmd->add_flag("-q,--quiet", diff.quiet, "Print nothing when the images are equal");
  return diffCmd;
}

// `export`: ExportOptions.
CLI::App* addExportCommand(CLI::App& cli, ExportOptions& exportShot) {
  CLI::App* exportCmd = cli.add_subcommand(
      "export", "Write the animated shot as one glTF 2.0 binary (.glb) for Blender, Houdini or a game engine: the hands as morph targets "
                "(one per frame), objects, camera and lights (KHR_lights_punctual), materials (docs/interop.md)");
  exportCmd->add_option("script", exportShot.script, "The .hf script")->required();
  exportCmd->add_option("-o,--output", exportShot.output, "The .glb file to write (written whole, or left as it was)")->required();
  exportCmd->add_option("--frames", exportShot.frames, "Frames to export: 12, 1-100, 1-100x2, comma lists (default: the shot's first to last frame)");
  exportCmd->add_flag("-q,--quiet", exportShot.quiet, "Print errors only");
  return exportCmd;
}

// `movie`: MovieOptions.
CLI::App* addMovieCommand(CLI::App& cli, MovieOptions& movie) {
  CLI::App* movieCmd = cli.add_subcommand("movie", "Encode a frame sequence as an H.264 MP4 (yuv420p, faststart) with the ffmpeg program");
  movieCmd->add_option("pattern", movie.pattern, "The frames, '#' run = frame number (e.g. frames/demo.####.png or .exr)")->required();
  movieCmd->add_option("output", movie.output, "The MP4 to write (e.g. frames/demo.mp4)")->required();
  movieCmd->add_option("--fps", movie.fps, "Frames per second (default: the frames' script FPS, from their EXRs, else 24)")
      ->check(finiteNumber<double>())->check(CLI::Range(0.001, 1000.0));
  movieCmd->add_flag("--burn-in", movie.burnIn, "Draw each frame's number at its bottom left");
  movieCmd->add_option("--frames", movie.frames, "Only these frames: 12, 1-100, 1-100x2, comma lists (default: the first to the last on disk)");
  movieCmd->add_flag("-q,--quiet", movie.quiet, "Print errors only");
  return movieCmd;
}

// `contact-sheet`: ContactSheetOptions.
CLI::App* addContactSheetCommand(CLI::App& cli, ContactSheetOptions& sheet) {
  CLI::App* sheetCmd = cli.add_subcommand("contact-sheet", "Lay a frame sequence out in a grid, each frame's number under it, as one image");
  sheetCmd->add_option("pattern", sheet.pattern, "The frames, '#' run = frame number (e.g. frames/demo.####.png or .exr)")->required();
  sheetCmd->add_option("output", sheet.output, "The image to write; its extension names the format (e.g. sheet.png)")->required();
  sheetCmd->add_option("--columns", sheet.columns, "Tiles per row (default: as many as frames, 8 at most)")->check(CLI::Range(1, 1000));
  sheetCmd->add_option("--width", sheet.width, "Each tile's width in pixels (default 256; the height keeps the frames' aspect)")->check(CLI::Range(8, 8192));
  sheetCmd->add_option("--frames", sheet.frames, "Only these frames: 12, 1-100, 1-100x2, comma lists (default: the first to the last on disk)");
  sheetCmd->add_flag("-q,--quiet", sheet.quiet, "Print errors only");
  return sheetCmd;
}

// `farm submit`: FarmSubmitOptions; returns the submit subcommand.
CLI::App* addFarmCommand(CLI::App& cli, FarmSubmitOptions& submit) {
  CLI::App* farmCmd = cli.add_subcommand("farm", "Render on a farm: submit a shot as a Slurm job array (see docs/farm.md)");
  farmCmd->require_subcommand(1);
  CLI::App* submitCmd = farmCmd->add_subcommand(
      "submit", "Submit SCRIPT as an sbatch --array of N tasks, each rendering its chunk with --skip-existing; prints the sbatch command");
  submitCmd->add_option("script", submit.script, "The .hf script")->required();
  submitCmd->add_option("render-args", submit.renderArgs, "After --: options for each task's `handfactory render` (e.g. -- --frames 1-240 -o /shared/shot/f.####)");
  submitCmd->add_option("--tasks", submit.tasks, "Number of array tasks (chunks of the frames)")->required()->check(CLI::Range(1, 1000000));
  submitCmd->add_option("--partition", submit.partition, "Slurm partition (default: the cluster's)");
  submitCmd->add_option("--record", submit.record, "Each task appends its frames' JSON lines to this file (render --record)");
  submitCmd->add_option("--job-name", submit.jobName, "Slurm job name (default: handfactory-<script name>)");
  submitCmd->add_option("--logs", submit.logs, "sbatch --output pattern for the tasks' logs (default: the job script's, handfactory-%A_%a.log)");
  submitCmd->add_option("--sbatch-script", submit.sbatchScript, "Job script (default: the installed, else the source tree's farm/slurm/render.sbatch)");
  submitCmd->add_flag("--wait", submit.wait,
                      "Wait until every task has ended (sbatch --wait), then check that every frame is on disk (render --list-missing); "
                      "exit non-zero when a task failed or a frame is missing");
  submitCmd->add_flag("--dry-run", submit.dryRun, "Print the sbatch command without running it");
  return submitCmd;
}
}  // namespace

int main(int argc, char** argv) {
  // First: a signal while a script or asset loads (or anything blocks) exits 130 as well.
  installInterruptHandlers();
  CLI::App cli{"handfactory " HF_VERSION ": renders HUMAN FACTORY / MIRANIM hand-animation scripts (.hf) to EXR/PNG frames", "handfactory"};
  cli.set_version_flag("--version", "handfactory " HF_VERSION "\n");
  cli.require_subcommand(1);

  RenderOptions render;
  CheckOptions check;
  FacetsOptions facets;
  PoseOptions pose;
  LandmarksOptions landmarks;
  std::string landmarkSide = "RIGHT";
  DiffOptions diff;
  FarmSubmitOptions submit;
  ExportOptions exportShot;
  MovieOptions movie;
  ContactSheetOptions sheet;
  CLI::App* renderCmd = addRenderCommand(cli, render);
  CLI::App* checkCmd = addCheckCommand(cli, check);
  CLI::App* facetsCmd = addFacetsCommand(cli, facets);
  CLI::App* poseCmd = addPoseCommand(cli, pose);
  CLI::App* landmarksCmd = addLandmarksCommand(cli, landmarks, landmarkSide);
  CLI::App* diffCmd = addDiffCommand(cli, diff);
  CLI::App* submitCmd = addFarmCommand(cli, submit);
  CLI::App* exportCmd = addExportCommand(cli, exportShot);
  CLI::App* movieCmd = addMovieCommand(cli, movie);
  CLI::App* sheetCmd = addContactSheetCommand(cli, sheet);

  // --limit NAME=VALUE on every command that reads a script (core/limits.h, docs/language.md).
  std::vector<std::string> limitArguments;
  std::string limitHelp = "Raise (or lower) a resource limit, NAME=VALUE, repeatable; VALUE may end in k, M, G, KiB, MiB or GiB. Limits:";
  for (const hf::ResourceLimitInfo& info : hf::kResourceLimits)
    limitHelp += "\n  " + std::string(info.name) + " (" + std::string(info.what) + ", default " + std::to_string(hf::ResourceLimits{}.*(info.member)) + ")";
  for (CLI::App* command : {renderCmd, checkCmd, facetsCmd, poseCmd, landmarksCmd, exportCmd})
    command->add_option("--limit", limitArguments, limitHelp)->take_all()->allow_extra_args(false);

  if (std::optional<std::string> unknown = hf::app::cli::unknownCommand(cli, argc, argv)) {
    std::fprintf(stderr, "handfactory: error: %s\n", unknown->c_str());
    return kExitUsage;
  }
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int status = cli.exit(e);
    return status == 0 ? 0 : kExitUsage;
  }
  if (std::optional<std::string> empty = hf::app::cli::emptyValue(cli, "handfactory")) {
    std::fprintf(stderr, "handfactory: error: %s\n", empty->c_str());
    return kExitUsage;
  }

  hf::ResourceLimits limits;
  for (const std::string& assignment : limitArguments) {
    std::string error;
    if (!hf::setResourceLimit(limits, assignment, &error)) {
      std::fprintf(stderr, "handfactory: error: %s\n", error.c_str());
      return kExitUsage;
    }
  }
  render.limits = check.limits = facets.limits = pose.limits = landmarks.limits = exportShot.limits = limits;

  try {
    if (*renderCmd) return runRender(render);
    if (*checkCmd) return runCheck(check);
    if (*facetsCmd) return runFacets(facets);
    if (*diffCmd) return runDiff(diff);
    if (*poseCmd) return runPose(pose);
    if (*exportCmd) return runExport(exportShot);
    if (*movieCmd) return runMovie(movie);
    if (*sheetCmd) return runContactSheet(sheet);
    if (*submitCmd) {
      std::error_code ec;
      const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
      if (!ec) submit.self = self.string();
      return runFarmSubmit(submit);
    }
    if (*landmarksCmd) {
      for (char& c : landmarkSide) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      landmarks.side = landmarkSide;
      return runLandmarks(landmarks);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "handfactory: error: %s\n", e.what());
    return kExitFailure;
  }
  return kExitUsage;
}
