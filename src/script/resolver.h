// The resolver: gives meaning to parsed commands, one handler per built-in command, and builds the
// Program (program.h) with every problem reported at its location. Internal to the script stage:
// the rest of the project calls resolveCommands / loadScript (resolve.h), never this class.
//
// Where the code is:
//   resolve.cpp          the shared context: set-up, the command table, dispatch, the key and
//                        declaration limits, key writing and merging; resolveCommands, loadScript
//   resolve_camera.cpp   the film camera: CAMERA FILMBACK, FOCUS OBJECT, CHAN; SHUTTER
//   resolve_scene.cpp    timing, picture and camera: FPS KEY FRAMES RESOLUTION SAMPLES OUTPUT
//                        BACKGROUND AMBIENT ENVIRONMENT ASSETS OCCLUSION CAMERA
//   resolve_objects.cpp  what is in the scene: LIGHT OBJECT MATERIAL
//   resolve_actors.cpp   the actor and its joints: SHOULDER ELBOW WRIST FINGER1 FINGER23 HAND ACTOR
//                        JOINT DEFORM CONTACT_SKIN RIG
//   resolve_grasp.cpp    grasping: OBJECTS AUTO_WRIST AUTO_F_1 AUTO_F_2_3
//   resolve_reach.cpp    the arm's inverse kinematics: REACH (and which of its keys later commands keep)
//   resolve_autograsp.cpp the autograsp: GRASP
//   resolve_motion.cpp   captured motion in: ANIMATION (and HAND ... ANIMATION's clip)
//   resolve_checks.cpp   the whole-script checks once every command is read (finish())
//   arg_reader.h         reading one command's arguments (numbers, keywords, key loops, joints)
//
// Adding a command: add its name to keywords.cpp (the built-ins user commands may not redefine),
// declare a handler `void name(ArgReader& args)` below with the commands of its topic, define it in
// that topic's file, and add {"NAME", &Resolver::name} to the table in resolve.cpp. A handler reads
// its arguments through `args` (the first problem is reported there and the reader goes bad, so
// check args.ok() before writing anything), then writes into program_. Keys go through admitKeys
// and writeKeys; an object name used before the whole script is read goes to pendingObjectRefs_
// and is checked in finish(). Document it in docs/language.md.
#pragma once

#include "script/arg_reader.h"
#include "script/diagnostics.h"
#include "script/parser.h"
#include "script/program.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace hf::script {

class Resolver {
 public:
  Resolver(const std::filesystem::path& scriptPath, Diagnostics& diagnostics, const ResourceLimits& limits);

  // Resolves every command in order, then runs the whole-script checks.
  void run(const std::vector<RawCommand>& commands);
  Program take() { return std::move(program_); }

 private:
  // ---- The shared context (resolve.cpp) ----
  using Handler = void (Resolver::*)(ArgReader&);
  struct CommandInfo {
    std::string_view name;
    Handler handler;
  };
  // Every built-in command the resolver handles (INCLUDE, DEFINE and END are the parser's).
  static std::span<const CommandInfo> table();
  void dispatch(const RawCommand& command);

  // Counts `count` keys about to be written by the command against ResourceLimits::keys (every key
  // written, overrides included). The command that would pass the limit is an error and writes
  // nothing; it is reported once, and the keys of later commands are dropped quietly.
  bool admitKeys(ArgReader& args, std::size_t count);
  // Counts an OBJECT or LIGHT command (`count` of them so far) against its limit; the first one
  // past it is an error, reported once.
  static bool admitDeclaration(ArgReader& args, std::size_t count, std::uint64_t limit, std::string_view limitName, bool& refused);
  // Writes `value` at the keys of a loop (ascending) on a track.
  void writeKeys(int trackIndex, const KeyLoop& keys, double value, const FileLoc& loc);
  // Merges a track's pending keys into its sorted prefix; of several values for one key the last
  // written wins.
  void mergeKeys(int trackIndex);
  // A file name as written in the script, resolved against the script's folder; the file must exist.
  // Otherwise reports "COMMAND: cannot find file" at the name (as OBJECT and HAND do).
  std::optional<std::filesystem::path> existingFile(ArgReader& args, const Token& token);

  // ---- Timing, picture and camera (resolve_scene.cpp) ----
  void fps(ArgReader& args);
  void key(ArgReader& args);
  void frames(ArgReader& args);
  void resolution(ArgReader& args);
  void samples(ArgReader& args);
  void output(ArgReader& args);
  void background(ArgReader& args);
  void ambient(ArgReader& args);
  void environment(ArgReader& args);
  void assets(ArgReader& args);
  void occlusion(ArgReader& args);
  void camera(ArgReader& args);
  void cameraFilmBack(ArgReader& args);
  void cameraFocusObject(ArgReader& args);
  void cameraChan(ArgReader& args);
  // Whether CAMERA `param` may be written after what came before (a lens is FOV or FOCAL; EYE,
  // LOOKAT, UP and an 8-column file's FOV are not written with CAMERA CHAN); reports why not at `at`.
  bool cameraParameterAllowed(ArgReader& args, const std::string& param, const FileLoc& at);
  // Remembers where the first FOV, FOCAL and EYE/LOOKAT/UP were written (cameraParameterAllowed).
  void noteCameraParameter(const std::string& param, const FileLoc& loc);
  // The value of CAMERA FOV, FOCAL, FSTOP or FOCUS, within its range; its name for messages.
  std::optional<double> readCameraValue(ArgReader& args, const std::string& param);
  static std::string cameraValueName(const std::string& param);
  void shutter(ArgReader& args);

  // ---- What is in the scene (resolve_objects.cpp) ----
  void light(ArgReader& args);
  void object(ArgReader& args);
  void material(ArgReader& args);
  // SKIN and NAILS name the hands' materials in MATERIAL, so no object may take them.
  static constexpr std::string_view kMaterialTargets[] = {"SKIN", "NAILS"};
  static bool isReservedMaterialTarget(std::string_view name);

  // ---- The actor and its joints (resolve_actors.cpp) ----
  void shoulder(ArgReader& args);
  void elbow(ArgReader& args);
  void wrist(ArgReader& args);
  void finger1(ArgReader& args);
  void finger23(ArgReader& args);
  void hand(ArgReader& args);
  void actor(ArgReader& args);
  void joint(ArgReader& args);
  void deform(ArgReader& args);
  void contactSkin(ArgReader& args);
  void rig(ArgReader& args);
  // The paper's joint commands: side, then `dofs` names the angle, then the keys and the value.
  void armCommand(ArgReader& args, JointKind kind, std::span<const std::string_view> dofs);
  // Sets the value (degrees) read after the key loop at each key of it on the joint's `dof` track.
  void setJointKeys(ArgReader& args, const JointRef& joint, Dof dof);

  // ---- Grasping (resolve_grasp.cpp) ----
  void objects(ArgReader& args);
  void autoWrist(ArgReader& args);
  void autoFinger1(ArgReader& args);
  void autoFinger23(ArgReader& args);
  void contact(ArgReader& args, ContactJoint command);

  // ---- The arm's inverse kinematics (resolve_reach.cpp) ----
  void reach(ArgReader& args);
  // The target after REACH's keyframe: `x y z`, or an object [FACET n]; false when reported.
  bool readReachTarget(ArgReader& args, ReachSolve& solve);
  // A joint command wrote `keys` on a track: a REACH before it that claimed one of them keeps the
  // command's value there (ReachSolve::kept).
  void noteReachOverrides(int trackIndex, const KeyLoop& keys);

  // ---- Captured motion in (resolve_motion.cpp) ----
  void animation(ArgReader& args);
  // [name|index] [START key] to the end of the command (the name or index required for HAND ...
  // ANIMATION); false when reported.
  bool readClipSelection(ArgReader& args, ClipDecl& clip, bool required);
  // A joint command wrote `keys` on a track: every clip read so far notes them (ClipDecl::later).
  void noteClipOverrides(int trackIndex, const KeyLoop& keys);

  // ---- The autograsp (resolve_autograsp.cpp) ----
  void grasp(ArgReader& args);

  // ---- Whole-script checks, once every command is read (resolve_checks.cpp) ----
  void finish();
  void normaliseKeys();
  void resolveObjectReferences();
  // The index into Program::objects of that name (case-insensitive), or -1.
  int objectIndexOf(const std::string& name) const;
  void checkFrame();
  void checkAttachmentOverlaps();
  void checkKeyTimes();
  void warnAboutKeys();
  // The KEY command of a key number (keyTimings is sorted by then), or nullptr.
  const KeyTiming* findTiming(int key) const;

  // Object names used before the whole script is read (objects may be declared later).
  struct ObjectRef {
    FileLoc loc;
    int length;
    std::string name;
    std::shared_ptr<const ExpansionFrame> expansion;
    bool material = false;  // a MATERIAL target: SKIN and NAILS are candidates for "did you mean"
  };

  // Where a command was written, for whole-script checks made once every command is read.
  struct Placed {
    FileLoc loc;
    int length = 1;
    std::shared_ptr<const ExpansionFrame> expansion;
  };

  Program program_;
  std::filesystem::path scriptDir_;
  Diagnostics& diagnostics_;
  const ResourceLimits limits_;
  std::string_view scriptFile_;  // the top-level script's display path (for an unlocated error)
  std::vector<ObjectRef> pendingObjectRefs_;
  // Names looked up by their upper-case spelling: hashed, so that declaring n lights or objects
  // (and checking each name is new) is linear, not quadratic. An object refused by the objects
  // limit maps to -1: known, so its references give no second error.
  std::unordered_map<std::string, std::size_t> lightIndex_;
  std::unordered_map<std::string, int> objectIndex_;
  std::map<int, KeyTiming> keyTimings_;   // KEY commands by key; Program::keyTimings in finish()
  std::vector<std::size_t> sortedKeys_;   // per track: how many of its keys are sorted and unique (writeKeys)
  std::uint64_t keysWritten_ = 0;         // every key written so far, overrides included
  bool keysRefused_ = false, objectsRefused_ = false, lightsRefused_ = false;
  std::optional<Placed> resolutionAt_, samplesAt_;  // the last RESOLUTION and SAMPLES commands
  // The camera's commands that exclude others: the first CAMERA FOV and CAMERA FOCAL (a lens is one
  // or the other), the first CAMERA EYE, LOOKAT or UP (not with a CAMERA CHAN file).
  std::optional<FileLoc> fovAt_, focalAt_, placementAt_;
  // The keys the REACH commands read so far will write (their angles' tracks at their keyframe and
  // HOLD keyframe), until a later joint command writes one of them (noteReachOverrides).
  struct ReachClaim {
    int track = -1;
    int key = 0;
    std::size_t reach = 0;   // into Program::reaches
    int angle = 0;           // into kReachAngles
  };
  std::vector<ReachClaim> reachClaims_;
};

}  // namespace hf::script
