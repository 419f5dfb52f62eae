// The Program: a resolved script, the plain-data IR every later stage reads.
//
// Everything here is validated: numbers are finite and in range, names are unique, and each record
// keeps the FileLoc of the command that made it so later stages can still point at the script.
#pragma once

#include "core/limits.h"
#include "core/math.h"
#include "script/joints.h"
#include "script/source.h"

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hf::script {

// The value a parameter takes at one keyframe number.
struct ScalarKey {
  int key = 0;
  double value = 0;
  FileLoc loc;
};

// A value at a time rather than at a keyframe number: the samples of an imported animation clip
// (ANIMATION, docs/interop.md "Importing animation"), one per frame of the clip. Never written by
// the resolver: the shot stage converts each clip and writes its samples into its own copy of the
// Program, as it does with the solvers' keys.
struct TimedKey {
  double time = 0;               // seconds
  double value = 0;
  FileLoc loc;                   // the ANIMATION (or HAND ... ANIMATION) command
};

// One animated parameter (for example "CAMERA.EYE.X"): values at keyframe numbers, sorted by key,
// at most one per key (a later command for the same key overrides an earlier one).
struct Track {
  std::string name;
  double restValue = 0;          // the value when the track has no key
  std::vector<ScalarKey> keys;
  // Imported clip samples, sorted by time, none at the time of one of `keys` (a key at the same
  // time wins). The timeline interpolates through both as one sequence of keys.
  std::vector<TimedKey> timedKeys;
  FileLoc restLoc;               // the command that set restValue (CAMERA's constant form); line 0: the default
  bool keyed() const { return !keys.empty() || !timedKeys.empty(); }
};

// An explicit KEY command: keyframe number -> time, plus Kochanek-Bartels shape parameters.
struct KeyTiming {
  int key = 0;
  double time = 0;          // seconds
  double tension = 0;       // all three in [-1, 1]; 0, 0, 0 is Catmull-Rom
  double continuity = 0;
  double bias = 0;
  FileLoc loc;
};

enum class LightKind { Point, Sun, Spot, Area };

struct LightDecl {
  std::string name;
  LightKind kind = LightKind::Point;
  Vec3f position{0, 0, 0};     // Point, Spot: where the light is (metres); Area: a corner
  Vec3f direction{0, -1, 0};   // Sun, Spot: the unit direction the light travels in
  Vec3f edgeU{0, 0, 0};        // Area: the rectangle is position + a edgeU + b edgeV, a, b in [0, 1];
  Vec3f edgeV{0, 0, 0};        //   it shines to the side of edgeU x edgeV only
  float coneAngle = 30;        // Spot: half-angle of the cone (degrees, (0, 90])
  float coneSoftness = 5;      // Spot: degrees inside the cone's edge over which it fades to 0, [0, coneAngle]
  float intensity = 1;         // Point, Spot: falls off with 1/d^2; Area: the same, as if concentrated
                               // at a point facing the receiver; Sun: irradiance
  Color3f color{1, 1, 1};
  FileLoc loc;
};

// ENVIRONMENT: the light from far away (fill). Without a file it is the constant AMBIENT colour.
struct EnvironmentDecl {
  std::filesystem::path file;  // a lat-long (equirectangular) HDR image, resolved against the script
  FileLoc fileLoc;
  float intensity = 1;         // multiplies the image
  float rotate = 0;            // degrees about +Y, turning the image's centre column from -Z towards -X;
                               // kept in (-360, 360) (the script's angle modulo 360)
  FileLoc loc;
};

enum class ObjectShape { File, Sphere, Box, Plane, Cylinder };

struct ObjectDecl {
  std::string name;               // unique, case-insensitive; referred to by OBJECTS, AUTO_*...
  ObjectShape shape = ObjectShape::File;
  std::filesystem::path file;     // File: resolved relative to the script that named it
  FileLoc fileLoc;                // File: where the file name was written
  float radius = 0.5f;            // Sphere, Cylinder
  float height = 1;               // Cylinder: along the object's own Y, centred on its origin
  Vec3f size{1, 1, 1};            // Box: edge lengths; Plane: size.x is the side length
  Vec3f at{0, 0, 0};              // translation (metres)
  Vec3f rotate{0, 0, 0};          // XYZ Euler angles (degrees), X applied first
  float scale = 1;                // uniform
  std::optional<Color3f> color;   // overrides the asset's base colour
  FileLoc loc;
};

// Output file pattern: '#' runs are replaced by the zero-padded frame number (Blender's convention).
struct OutputDecl {
  std::string pattern;            // e.g. "frames/shot.####.exr"
  FileLoc loc;
};

// Indices into Program::tracks of the camera's animated parameters.
struct CameraTracks {
  int eye[3] = {-1, -1, -1};
  int lookAt[3] = {-1, -1, -1};
  int up[3] = {-1, -1, -1};
  int fov = -1;                   // vertical field of view, degrees
  int focal = -1;                 // focal length, mm; rest 0: the lens is the FOV
  int fStop = -1;                 // rest 0: a pinhole
  int focus = -1;                 // focus distance, metres along the view axis; rest 0: the distance to LOOKAT
};

// CAMERA FILMBACK w h [HORIZONTAL|VERTICAL]: which side of the film back a FOCAL maps onto the image.
enum class SensorFit { Horizontal, Vertical };

// The camera's settings that are not animated tracks.
struct CameraSettings {
  Vec2f filmBack{36, 24};         // millimetres (a full-frame 35 mm still's), width and height
  SensorFit fit = SensorFit::Horizontal;
  std::string focusObject;        // CAMERA FOCUS OBJECT name: focus on its origin (empty: the FOCUS track)
  int focusObjectIndex = -1;      // into Program::objects
  FileLoc focusObjectLoc;
};

// CAMERA CHAN file: a tracked camera from a Nuke channel file, one line per frame: frame, translate
// x y z (metres), rotate x y z (degrees, Nuke's default order ZXY: the Z rotation applied first,
// then X, then Y), and optionally the vertical field of view (degrees). The camera looks down its
// local -Z with +Y up. It replaces EYE, LOOKAT and UP (and FOV when the file has the column).
struct CameraFile {
  struct Sample {
    double frame = 0;             // the file's frame number: at time frame / FPS
    Vec3f translate{0, 0, 0};
    Vec3f rotateDegrees{0, 0, 0};
    float fovDegrees = 0;         // when hasFov
  };
  std::filesystem::path file;
  std::vector<Sample> samples;    // sorted by frame, at least one, frames distinct
  bool hasFov = false;            // the file's lines have 8 columns
  FileLoc loc;
};

// SHUTTER: motion blur over [open, close], in frames relative to the frame's own time (centred:
// -0.25 to 0.25 is a 180-degree shutter), sampled at `steps` evenly spaced times.
struct Shutter {
  double open = 0, close = 0;     // close - open in [0, 1]; equal: no motion blur
  int steps = 2;                  // time steps of the hands' deformation and the objects' and camera's motion, 2 to 16
  bool blurs() const { return close > open; }
};

// Limits and JLD parameters of one joint; JOINT changes them. A joint's defaults are
// defaultJointSettings(joint), from the values in joints.h.
struct JointSettings {
  JointRef joint;
  std::string name;               // "RIGHT.INDEX.KNUCKLES2"
  std::optional<Vec3f> axis;      // JOINT ... AXIS: rest flexion axis in the actor's rest frame
  double limits[kDofCount] = {0, 0, 0, 0};  // degrees, per Dof; limits[Flexion] is the maximum flexion
  double inflation = 0;           // joint rounding amplitude (6.1); 0 turns rounding off
  double rounding = kDefaultRounding;  // proximity: portion of the distal segment rounded (the
                                  // proximal segment's area is 2/3 of it)
  double muscle = 0;              // muscle inflation amplitude (6.2); 0 turns it off
  double musclePeak = kDefaultMusclePeak;  // where along the segment the muscle peaks, (0, 1)
  int tracks[kDofCount] = {-1, -1, -1, -1};  // Program::tracks index per Dof; -1 where the joint has none
};

// The settings a joint has until JOINT changes them: defaultLimit per Dof, defaultInflation,
// kDefaultRounding, defaultMuscle, kDefaultMusclePeak, no AXIS, and no tracks (the resolver makes them).
JointSettings defaultJointSettings(const JointRef& joint);
// Every joint's default settings, in jointAt() order.
std::vector<JointSettings> allDefaultJointSettings();

struct HandDecl {
  bool procedural = true;         // HAND side DEFAULT
  float detailMillimetres = 3.0f; // HAND side DEFAULT DETAIL mm: the procedural hand's level of detail
                                  // (its polygoniser's cell size), 0.5 .. 20; 3 gives 83k triangles
  std::filesystem::path file;     // HAND side file.glb, resolved against the script's folder
  FileLoc loc;
};

// DEFORM JLD / LBS / DQS / RIGID: the paper's operators, or a baseline (linear blend skinning,
// dual-quaternion skinning, the rigid covering).
enum class DeformMode { Jld, Lbs, Dqs, Rigid };
// The DEFORM command's word for each mode, in DeformMode's order.
inline constexpr std::string_view kDeformModeNames[] = {"JLD", "LBS", "DQS", "RIGID"};

// RIG MAP joint "node": which node of a glTF hand is one of our joints.
struct RigMapping {
  JointRef joint;
  std::string node;
  FileLoc loc;
};

// MATERIAL target ...: overrides of a material. The target is an object's name, or SKIN / NAILS
// for both hands' skin and nails.
enum class MaterialTarget { Object, Skin, Nails };

struct MaterialDecl {
  MaterialTarget target = MaterialTarget::Object;
  std::string object;             // the target as written: the object's name, or SKIN / NAILS
  int objectIndex = -1;           // Object: into Program::objects (-1 when the name is unknown)
  std::optional<Color3f> baseColor;
  std::optional<float> metallic;
  std::optional<float> roughness;
  std::optional<float> wrap;                  // WRAP w: wrap lighting (skin look), [0, 1]
  std::optional<Color3f> subsurfaceColor;     // SUBSURFACE r g b: tint of the wrapped light
  std::optional<std::filesystem::path> texture;    // TEXTURE file: base colour texture (sRGB), resolved
  std::optional<std::filesystem::path> normalMap;  // NORMALMAP file: tangent-space normal map
  std::optional<float> normalScale;           // NORMALSCALE s
  std::optional<float> alphaCutoff;           // ALPHACUTOFF c: cut out where alpha < c
  FileLoc textureLoc, normalMapLoc;           // where the file names were written
  FileLoc loc;
};

// ANIMATION side FILE clip.glb [name|index] [START key], or HAND side file.glb ANIMATION name|index
// [START key]: a glTF animation clip of a skinned hand, converted to the side's joint angles by the
// shot stage (docs/interop.md, "Importing animation").
struct ClipDecl {
  Side side = Side::Right;
  std::filesystem::path file;        // resolved against the script's folder (exists)
  bool fromHand = false;             // HAND ... ANIMATION: the hand's own file
  std::optional<std::string> name;   // the animation's name, as written
  std::optional<int> index;          // or its index (>= 0; checked against the file by the shot)
                                     // neither: the file's first animation (index 0)
  int startKey = 0;                  // START: the clip's time 0 is at this keyframe's time
  // The joint keys written by commands after this one on the side's tracks (the key loops as
  // written): those commands win over the clip on the keys' span of time.
  struct LaterKeys {
    int track = -1;                  // into Program::tracks
    int first = 0, last = 0, step = 1;
  };
  std::vector<LaterKeys> later;
  FileLoc loc, fileLoc, clipLoc;     // the command, the file name, the name or index (line 0: none)
  int fileLength = 1, clipLength = 1;
};

// OBJECTS object finger side knuckle start stop (paper section 9).
struct AttachmentDecl {
  std::string object;
  int objectIndex = -1;           // into Program::objects
  JointRef joint;
  double start = 0, stop = 0;     // seconds, start < stop
  FileLoc loc;
};

enum class ContactJoint { Wrist, Finger1, Finger23 };

// AUTO_WRIST / AUTO_F_1 / AUTO_F_2_3: solve a flexion angle at a keyframe so that a hand vertex
// touches an object's facet (paper section 7).
// The EPS range of AUTO_* (metres), which the solvers meet: down to 1 micrometre (the vertex is
// deformed in single precision, whose steps a metre from the origin are 0.06 to 0.12 micrometres;
// a crossing of the plane cannot be pinned finer than the deformation resolves it), up to 10 cm.
inline constexpr double kMinContactEpsilon = 1e-6;
inline constexpr double kMaxContactEpsilon = 0.1;

struct ContactSolve {
  ContactJoint command = ContactJoint::Wrist;
  int key = 0;
  JointRef joint;                 // the joint whose flexion is solved
  std::string vertex;             // a vertex number or a landmark name, as written
  std::optional<int> vertexIndex; // when written as a number
  std::string object;
  int objectIndex = -1;
  int facet = 0;
  double distance = 0;            // DIST: the wanted signed distance (metres), 0 = contact
  double epsilon = 1e-4;          // EPS: tolerance on the distance (metres), 0.1 mm
  std::optional<int> holdUntil;   // HOLD k2: the solved angle is also the key at k2 (> key), so the
                                  // grasp stays closed to its release
  FileLoc loc, vertexLoc, facetLoc;
};

// REACH: the arm's inverse kinematics at a keyframe (docs/grasping.md, "REACH"). These seven angles
// are what it solves (the shoulder flexion, pivot and twisting, elbow flexion and twisting,
// wrist flexion and pivot); every other angle, the abductions included, stays as keyed.
struct ReachAngle {
  JointKind joint = JointKind::Shoulder;
  Dof dof = Dof::Flexion;
};
inline constexpr std::array<ReachAngle, 7> kReachAngles = {{{JointKind::Shoulder, Dof::Flexion},
                                                            {JointKind::Shoulder, Dof::Pivot},
                                                            {JointKind::Shoulder, Dof::Twisting},
                                                            {JointKind::Elbow, Dof::Flexion},
                                                            {JointKind::Elbow, Dof::Twisting},
                                                            {JointKind::Wrist, Dof::Flexion},
                                                            {JointKind::Wrist, Dof::Pivot}}};
// The standoff of a REACH at an object without STANDOFF (metres): a few millimetres short of the
// surface, from where a grasp closes onto it.
inline constexpr double kDefaultReachStandoff = 0.003;
inline constexpr double kMaxReachStandoff = 1.0;  // metres (STANDOFF is written in millimetres: 1000)

// REACH side landmark key target [APPROACH dx dy dz] [STANDOFF mm] [HOLD key2], the target being
// `x y z` or `object [FACET n]`.
struct ReachSolve {
  Side side = Side::Right;
  std::string landmark;              // a landmark name of that side's hand, as written
  int key = 0;
  std::optional<Vec3f> point;        // TARGET x y z (world, metres); absent: an object
  std::string object;                // TARGET object: its name as written
  int objectIndex = -1;              // into Program::objects (finish())
  std::optional<int> facet;          // FACET n: aim at that facet's centre instead of the object's
  std::optional<Vec3f> approach;     // APPROACH: unit; the direction the hand moves in, which the palm
                                     // faces. Absent: for an object, from the landmark (at the pose
                                     // REACH starts from) toward the aimed point; for a point, no
                                     // orientation is asked for
  double standoff = 0;               // metres, held back from the target against the approach: STANDOFF
                                     // (millimetres in the script), kDefaultReachStandoff for an object
  std::optional<int> holdUntil;      // HOLD key2 (> key): the same angles are keys at key2 too
  // Keys a later command wrote over this REACH's: that command wins. At `key` the angle is held at
  // the script's value and REACH solves the others around it; at holdUntil it is not written.
  struct KeptKey {
    int angle = 0;                   // into kReachAngles
    int key = 0;
  };
  std::vector<KeptKey> kept;
  FileLoc loc, landmarkLoc, targetLoc, facetLoc;
  int targetLength = 1;              // the target's first word, for carets
};

// GRASP side object key [HOLD key2] [TYPE POWER|PRECISION|PINCH] [DIGITS finger...] [BY finger
// KNUCKLES1|KNUCKLES2|KNUCKLES3 | BY WRIST] (docs/grasping.md, "GRASP"): the chosen digits close
// against the object at `key` (grasp::solveGrasps), and the object is held from key to key2.
enum class GraspType { Power, Precision, Pinch };
inline constexpr std::string_view kGraspTypeNames[] = {"POWER", "PRECISION", "PINCH"};

struct GraspSolve {
  Side side = Side::Right;
  std::string object;                // as written
  int objectIndex = -1;              // into Program::objects (finish())
  int key = 0;
  std::optional<int> holdUntil;      // HOLD key2 (> key): the closed angles are keys at key2 too, and
                                     // the object is held from key to key2; absent: closed, not held
  GraspType type = GraspType::Power;
  // The digits that close (thumb to pinky): TYPE's (POWER all five, PRECISION all five by their
  // fingertips, PINCH thumb and index), or DIGITS' list when it is given.
  std::array<bool, 5> digits{true, true, true, true, true};
  bool digitsGiven = false;          // DIGITS was written
  std::optional<JointRef> carrier;   // BY: the joint that holds the object; absent: the solver chooses
  FileLoc loc, objectLoc, carrierLoc;
};

struct Program {
  std::filesystem::path scriptPath;   // the top-level script
  ResourceLimits limits;              // what loadScript was given; later stages bound their work by it too
  double fps = 24;
  std::vector<KeyTiming> keyTimings;  // explicit KEY commands only, sorted by key
  std::optional<int> firstFrame;      // FRAMES; absent: first to last key
  std::optional<int> lastFrame;
  int width = 1920;
  int height = 1080;
  int samples = 16;                   // per pixel
  std::optional<OutputDecl> output;
  Color3f background{0.0f, 0.0f, 0.0f};
  bool opaqueBackground = false;      // BACKGROUND ... OPAQUE: the EXR's RGB holds the background, A = 1
  Color3f ambient{0.06f, 0.065f, 0.075f};
  std::vector<Track> tracks;
  CameraTracks camera;
  CameraSettings cameraSettings;
  std::optional<CameraFile> cameraFile;  // CAMERA CHAN
  Shutter shutter;
  std::vector<LightDecl> lights;
  std::optional<EnvironmentDecl> environment;
  float occlusionRadius = 0.1f;       // OCCLUSION: ambient occlusion ray length (metres); 0 turns it off
  int occlusionSamples = 1;           // OCCLUSION ... SAMPLES n: rays per pixel sample
  std::vector<ObjectDecl> objects;
  std::vector<MaterialDecl> materials;
  // ASSETS ALLOW folder: folders (resolved against the script's folder, existing) that glTF buffer
  // and image URIs may reach besides the glTF's own folder (docs/language.md, "Asset policy").
  std::vector<std::filesystem::path> assetFolders;

  // The actor (both arms and hands).
  // kJointCount entries, in jointAt() order. A Program not built by the resolver has the defaults
  // too (without tracks), so every stage reads the same JOINT settings whoever made the Program.
  std::vector<JointSettings> joints = allDefaultJointSettings();
  std::optional<HandDecl> hands[2];   // indexed by Side
  Vec3f actorPosition{0, 0, 0};
  Vec3f actorOrientation{0, 0, 0};    // yaw, pitch, roll in degrees
  DeformMode deform = DeformMode::Jld;
  // CONTACT_SKIN ON / OFF: under DEFORM JLD, the pads of a skin that meets a held object flatten
  // onto it with a bulge round the contact that keeps each pad's volume (grasp/contact_skin.h).
  bool contactSkin = true;
  std::vector<RigMapping> rigMappings;
  std::vector<ClipDecl> clips;        // ANIMATION and HAND ... ANIMATION, in script order
  std::vector<AttachmentDecl> attachments;
  std::vector<ContactSolve> contacts;
  std::vector<ReachSolve> reaches;    // REACH, in script order (solved before the AUTO_* contacts)
  std::vector<GraspSolve> grasps;     // GRASP, in script order (solved after REACH and AUTO_*)

  const JointSettings& joint(const JointRef& ref) const { return joints[jointIndex(ref)]; }

  // The index of the object of that name (case-insensitive), or -1. A linear search, for one-off
  // look-ups; the records the resolver links carry their indices (objectIndex).
  int findObject(std::string_view name) const;
  // The largest keyframe number below `key` that a KEY command or any track's key uses, or -1.
  int keyBefore(int key) const;
  // The track of that name (upper-case, e.g. "CAMERA.FOV"), or nullptr.
  const Track* findTrack(std::string_view name) const {
    for (const Track& track : tracks)
      if (track.name == name) return &track;
    return nullptr;
  }
};

}  // namespace hf::script
