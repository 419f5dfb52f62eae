// A shot: a resolved script with its assets loaded into a render scene, ready to render any frame.
// This is where the stages meet: script -> anim (timeline) -> model (assets) -> render.
#pragma once

#include "anim/pose.h"
#include "anim/timeline.h"
#include "grasp/attachment.h"
#include "grasp/autograsp.h"
#include "grasp/contact.h"
#include "grasp/contact_skin.h"
#include "grasp/reach.h"
#include "jld/dqs.h"
#include "jld/finger_contact.h"
#include "jld/jld.h"
#include "jld/lbs.h"
#include "jld/palm_contact.h"
#include "jld/rigid.h"
#include "jld/volume_restore.h"
#include "mesh/asset_policy.h"
#include "mesh/mesh_analysis.h"
#include "hand/hand_rig.h"
#include "hand/motion_import.h"
#include "hand/procedural_hand.h"
#include "skeleton/skeleton.h"
#include "mesh/embree_device.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "script/diagnostics.h"
#include "script/program.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hf::shot {

struct MaterialImages;  // a MATERIAL command's image files, read once (src/shot/shot_internal.h)

// Where Shot::prepareFrame's time went, in seconds of wall clock (std::chrono::steady_clock), for
// bench/frame_bench.cpp. The three phases are disjoint; their sum is all of prepareFrame but a few
// clock reads.
struct FrameTimings {
  // The timeline sampled into the pose, forward kinematics, and the held objects' transforms
  // from their joints (grasp::objectToWorldAt).
  double timelineAndFk = 0;
  // The hands' surfaces deformed for the script's DEFORM mode: JLD's pose job, JLD/LBS/rigid
  // positions, the normals, and Scene::updateDeformableMesh copying them into the scene and
  // Embree's vertex buffer (called from inside the deformation); the skeleton view's mesh too.
  double deform = 0;
  // The scene update: Scene::setInstanceTransform of the moved objects and Scene::commit, i.e.
  // Embree refitting the hands' BVHs and rebuilding the top level.
  double bvhUpdate = 0;
};

class Shot {
 public:
  // Loads every object's asset into `device`'s scene, builds and binds the hands, solves the AUTO_*
  // contacts (their angles become key values of the shot's own copy of the program) and plans the
  // objects' OBJECTS motions. Asset and solver problems are reported to `diagnostics` at the script
  // location that caused them; check diagnostics.hasErrors() afterwards.
  // `skeletonView`: draw the actor as its skeleton (segments as cylinders, joints as spheres: the
  // paper's wire-frame view of the hand) instead of its skin.
  Shot(const script::Program& program, mesh::EmbreeDevice& device, script::Diagnostics& diagnostics, bool skeletonView = false);

  // The program as rendered: the script's, with the REACH and AUTO_* solutions written in as keys.
  const script::Program& program() const { return program_; }
  const anim::Timeline& timeline() const { return *timeline_; }
  // What each AUTO_* found, in script order (the failed ones are errors instead).
  const std::vector<grasp::ContactResult>& contacts() const { return contacts_; }
  // What each REACH found, in script order (the failed ones are errors instead).
  const std::vector<grasp::ReachResult>& reaches() const { return reaches_; }
  // What each solved GRASP found (after the REACH and AUTO_* solves), in script order.
  const std::vector<grasp::GraspResult>& grasps() const { return grasps_; }
  // What each imported animation clip gave (ANIMATION, HAND ... ANIMATION), in script order; a clip
  // that failed is an error instead.
  struct ClipReport {
    std::size_t clip = 0;               // into Program::clips
    std::string animation;              // its name in the file ("" when unnamed)
    int animationIndex = 0;
    int frames = 0;                     // samples written per curve (before later commands took theirs)
    double start = 0, stop = 0;         // seconds in the shot: the span the clip covers
    std::vector<hand::ClipJointReport> joints;  // per joint it drives: the largest projection residual
  };
  const std::vector<ClipReport>& clips() const { return clipReports_; }
  const render::Scene& scene() const { return *scene_; }
  // The lights, environment and occlusion the script asks for (three-point lighting without LIGHT).
  const render::Lighting& lighting() const { return lighting_; }

  // What the id AOV's values are: "1=APPLE 2=RIGHT.SKIN 3=RIGHT.NAILS", each id and its object
  // (an OBJECT's name, a hand's SKIN or NAILS, or SKELETON), stored with the EXR.
  std::string idLegend() const;

  // The camera at a frame, from the animated CAMERA tracks (or the CAMERA CHAN file), focused on
  // the FOCUS OBJECT where prepareFrame last put it.
  render::Camera cameraAt(int frame) const;
  // Motion blur: the times (seconds) of the SHUTTER's time steps around a frame, from its open to
  // its close; the frame's own time alone without a SHUTTER. prepareFrame poses the scene at these.
  std::vector<double> shutterTimes(int frame) const;
  // The camera at each of shutterTimes(frame), for render::renderFrameInto's camera steps.
  std::vector<render::Camera> shutterCameras(int frame) const;

  // `check` (and every command that builds a Shot) evaluates the camera at each key of its tracks
  // and at each frame between their first and last key, when there are at most this many frames
  // (12 hours at 24 fps; a longer keyed camera is checked at its keys only): a camera that cannot
  // render there (render::cameraProblem) is an error at the CAMERA command that set it.
  static constexpr double kMaxCameraFramesChecked = 1'000'000;

  // Poses the actor for a frame: joint angles from the timeline, forward kinematics, the hands'
  // surfaces deformed and refitted in the scene, held objects moved with their joints. With a
  // SHUTTER, the scene has a time step per shutterTimes(frame): the pose is evaluated, the hands
  // deformed and the held objects placed at each (the shading, the posed state the other commands
  // read and the focus object are the shutter's open). Call before rendering the frame. With `timings`, overwrites *timings with the time of each phase (all zero
  // when nothing moves and prepareFrame returns at once).
  void prepareFrame(int frame, FrameTimings* timings = nullptr);

  const skeleton::Skeleton& skeleton() const { return skeleton_; }
  // The Embree device the shot was built on (for the commands' own queries: check --contacts).
  mesh::EmbreeDevice& device() const { return device_; }
  std::span<const Mat44f> worldFrames() const { return worldFrames_; }

  // A hand's skin as prepareFrame left it (the rest pose before the first call).
  struct HandView {
    script::Side side;
    std::span<const Vec3f> positions;  // deformed skin vertices
    const hand::HandModel* model;     // its rest mesh and landmarks (hand/landmarks.h)
    std::uint32_t tips[5];             // per finger (THUMB..PINKY), its fingertip vertex
    std::span<const Vec3f> nails;      // deformed nail vertices (model->nails' triangles); empty
                                       // for a hand without nails
    std::span<const Vec3f> normals;    // its shading normals, one per skin vertex, as prepareFrame left them
                                       // (the rest mesh's own before the first frame); empty without normals
    bool posed = true;                 // prepareFrame deforms it; false when its skin could not be
                                       // added to the scene (that error is reported): at rest
  };
  std::vector<HandView> hands() const;
  // Per Program::objects entry: its asset (empty when it failed to load) and where prepareFrame put it.
  const std::vector<mesh::Model>& objectModels() const { return objectModels_; }
  const std::vector<Mat44f>& objectTransforms() const { return objectWorld_; }
  // What the contact-aware skin did to a side's skin in the last prepareFrame (CONTACT_SKIN, under
  // DEFORM JLD; all zero for a side without a hand, or when its skin touched no held object).
  grasp::ContactSkinReport contactSkinReport(script::Side side) const;

 private:
  // One surface of a hand (the skin, the nails) bound to the skeleton for the script's DEFORM mode,
  // with its per-frame arrays. It holds no pointer to its rest mesh (that lives in the same HandRig,
  // which moves when hands_ grows): deform() is given the mesh.
  struct Surface {
    jld::JldBinding jld;
    jld::FingerContactBinding fingerContact;  // JLD on the skin: the digits' contacts (empty: none)
    jld::PalmContactBinding palmContact;      // JLD on the default hand's skin: the digits against its palm (empty: none)
    jld::VolumeRestoreBinding volumeRestore;  // JLD on the default hand's skin: the fingers' volume (empty: none)
    std::vector<float> volumeScratch;         // its job's scratch
    // JLD on the skin, CONTACT_SKIN ON and a script that holds objects: the pads on held objects
    // (empty: none), its job's scratch, its normals' weights and its last report.
    grasp::ContactSkinBinding contactSkin;
    std::vector<float> contactScratch, contactNormalWeight;
    grasp::ContactSkinReport contactReport;
    jld::LbsBinding lbs;  // LBS and DQS
    jld::RigidBinding rigid;
    mesh::VertexTriangles adjacency;   // for the normals recomputed from the deformed surface (JLD, LBS, DQS)
    // JLD on the default hand (its field normals) or a glTF hand with normals: each vertex's frame
    // neighbour and its rest normal's coordinates in its rest frame, for carrying those normals
    // through (mesh::NormalTransferJob); empty otherwise.
    std::vector<std::uint32_t> neighbours;
    std::vector<Vec3f> transferCoordinates;
    std::vector<Vec3f> positions, normals, faceScratch;
    std::vector<float> jldScratch;
    int mesh = -1;
  };
  // One side's hand and arm.
  struct HandRig {
    script::Side side;
    hand::HandModel model;
    Surface skin, nails;
    std::optional<jld::LbsBinding> fileWeights;  // a glTF hand's own skin weights (DEFORM LBS, DQS)
    std::uint32_t tips[5] = {0, 0, 0, 0, 0};     // fingertip vertices (landmarks, or nearest the tip joints)
  };

  // The constructor's steps, in the order it runs them. `objectId` is the id AOV's next value: each
  // step that adds to the scene takes its ids from it and appends "id=name" to idNames_.
  // Reads program_.objects and their MATERIALs; writes objectModels_, objectWorld_, objectShapes_,
  // objectInstances_ (one scene prototype per distinct asset, one instance per loaded object).
  void loadObjects(const std::vector<MaterialImages>& materialImages, const mesh::AssetPolicy& assetPolicy, std::uint32_t& objectId,
                   script::Diagnostics& diagnostics);
  // Reads program_.hands (glTF ones) and its RIG MAP lines; writes `rigged` per side that loaded,
  // and the skin it was rigged from (`skins`: the clips match their joints against it).
  void rigGltfHands(const skeleton::Skeleton& defaultSkeleton, const mesh::AssetPolicy& assetPolicy,
                    std::optional<hand::RiggedHand> (&rigged)[2], std::optional<hand::SkinnedHand> (&skins)[2],
                    script::Diagnostics& diagnostics) const;
  // Reads program_ and the rigged hands' layouts; writes skeleton_, actor_, jointParameters_, the
  // rest pose (initialFrames_, initialFlexion_) and sizes the per-frame arrays.
  void buildActorSkeleton(const std::optional<hand::RiggedHand> (&rigged)[2]);
  // Reads program_.hands, the skeleton and MATERIALs; writes hands_ (built, bound, with their
  // fingertips) and, unless `skeletonView`, adds their skin and nails to the scene.
  void buildHands(const skeleton::Skeleton& defaultSkeleton, const std::optional<hand::RiggedHand> (&rigged)[2],
                  const std::vector<MaterialImages>& materialImages, bool skeletonView, std::uint32_t& objectId,
                  script::Diagnostics& diagnostics);
  // Reads the rigged hand (or builds the default one); writes hand.model and hand.fileWeights.
  // Returns whether a glTF hand came with its own normals.
  bool makeHandModel(HandRig& hand, const script::HandDecl& decl, const skeleton::Skeleton& defaultSkeleton,
                     const std::optional<hand::RiggedHand>& rigged) const;
  // Reads hand.model and skeleton_; writes hand.skin and hand.nails bound for program_.deform.
  void bindHand(HandRig& hand, const std::optional<hand::RiggedHand>& rigged, bool hadNormals);
  // Reads hand.model's landmarks (or skeleton_'s tip joints); writes hand.tips.
  void findFingertips(HandRig& hand) const;
  // Reads program_'s SKIN / NAILS MATERIALs; writes hand.model's materials, idNames_ and the scene
  // meshes hand.skin.mesh / hand.nails.mesh.
  void addHandToScene(HandRig& hand, const script::HandDecl& decl, const std::vector<MaterialImages>& materialImages,
                      std::uint32_t& objectId, script::Diagnostics& diagnostics);
  // Reads program_.clips, the rigged hands and skeleton_; writes each clip's joint angles into
  // program_'s tracks as timed keys (shot_motion.cpp: the precedence rule), clipReports_, and
  // rebuilds timeline_.
  void importClips(const skeleton::Skeleton& defaultSkeleton, const std::optional<hand::RiggedHand> (&rigged)[2],
                   const std::optional<hand::SkinnedHand> (&skins)[2], const mesh::AssetPolicy& assetPolicy, script::Diagnostics& diagnostics);
  // Reads hands_, skeleton_, program_.reaches, program_.contacts and program_.grasps; writes the
  // solved keys into program_ (the REACHes' first, the GRASPs' last, their holds into
  // program_.attachments), rebuilds timeline_ and writes reaches_, contacts_ and grasps_.
  void solveContacts(script::Diagnostics& diagnostics);
  // Reads program_.attachments and timeline_; writes objectMotions_ and objectsMove_.
  void planObjectMotions();
  // Reads skeleton_; writes the bone template and skeletonMesh_ (the skeleton view's scene mesh).
  void addSkeletonView(std::uint32_t& objectId);
  // Reads program_'s LIGHT, AMBIENT, OCCLUSION and ENVIRONMENT (or the first frame's camera for
  // three-point lighting); writes lighting_.
  void buildLighting(script::Diagnostics& diagnostics);

  void bindSurface(Surface& surface, const mesh::TriangleMesh& rest, script::Side side, const jld::LbsBinding* fileWeights = nullptr,
                   bool authoredNormals = false, std::span<const int> ownSegments = {});
  // JLD, LBS and DQS: the adjacency for normals recomputed from the deformed surface and, for a
  // mesh with its own normals (authoredNormals), what carries them through (NormalTransferJob).
  void bindSurfaceNormals(Surface& surface, const mesh::TriangleMesh& rest, bool authoredNormals);
  // After JLD, LBS or DQS moved surface.positions: its normals from the deformed facets, the mesh's
  // own carried through where it has them. False when a job refuses its arrays.
  bool followSurface(const mesh::TriangleMesh& rest, Surface& surface);
  void deform(const mesh::TriangleMesh& rest, Surface& surface);
  void buildSkeletonMesh();
  void updateSkeletonMesh();

  void checkCamera(script::Diagnostics& diagnostics) const;
  render::Camera cameraAtTime(double time) const;

  mesh::EmbreeDevice& device_;
  script::Program program_;                 // a copy: the solvers' keys are written into it
  std::optional<anim::Timeline> timeline_;  // of program_, rebuilt once the solvers have run
  std::vector<grasp::ContactResult> contacts_;
  std::vector<grasp::ReachResult> reaches_;
  std::vector<grasp::GraspResult> grasps_;
  std::vector<ClipReport> clipReports_;
  std::vector<mesh::Model> objectModels_;  // per Program::objects entry (empty: failed to load)
  std::vector<int> objectInstances_;        // per object: its scene instance, or -1
  std::vector<grasp::ObjectMotion> objectMotions_;
  std::vector<Mat44f> objectWorld_;         // per object, this frame's objectToWorld
  std::vector<Mat44f> objectShapes_;        // per object, its prototype's unit shape to its own size
                                            // (a primitive's scale; identity for a file): its
                                            // scene instance is objectShapes_[o] * objectWorld_[o]
  bool objectsMove_ = false;
  // The contact-aware skin: per object with an OBJECTS interval, its surface in the world, refitted
  // at each time it is held (null: never held, or no mesh); the ones held at the time being posed.
  std::vector<std::unique_ptr<grasp::SurfaceIndex>> heldSurfaces_;
  std::vector<const grasp::SurfaceIndex*> heldNow_;
  // Reads objectMotions_ and objectWorld_ at `time`; writes heldNow_ (refitting heldSurfaces_).
  void gatherHeldSurfaces(double time);
  std::unique_ptr<render::Scene> scene_;
  render::Lighting lighting_;
  std::vector<std::string> idNames_;        // "id=name", in id order
  skeleton::Skeleton skeleton_;
  Mat44f actor_;
  anim::Pose pose_;
  std::vector<Mat44f> worldFrames_;
  std::vector<float> verticalFlexion_;
  std::vector<Mat44f> motions_;  // scratch for the rigid covering and LBS, one per joint
  std::vector<jld::DualQuaternion> dualMotions_;  // scratch for DQS, one per joint
  std::vector<jld::JointParameters> jointParameters_;
  std::vector<Mat44f> initialFrames_;   // the rest pose (all angles 0, no actor transform): JLD's initial pose
  std::vector<float> initialFlexion_;
  jld::JldPose jldPose_[2];            // per side (script::Side), this frame's
  std::vector<HandRig> hands_;
  // Skeleton view: one mesh of a cylinder per segment and a sphere per joint, re-posed per frame.
  struct BonePart {
    int joint;        // the sphere's joint, or the cylinder's proximal joint
    int child;        // the cylinder's distal joint; -1 for a sphere
    float radius;
  };
  std::vector<BonePart> boneParts_;
  mesh::TriangleMesh boneTemplate_;        // unit parts, concatenated; see updateSkeletonMesh
  std::vector<int> bonePartOfVertex_;
  std::vector<Vec3f> bonePositions_, boneNormals_;
  int skeletonMesh_ = -1;
};

// A script loaded as a shot, for the commands that need the whole scene (check, pose, landmarks):
// parsed and resolved, its assets loaded, its AUTO_* solved. Everything it refers to lives here.
struct LoadedShot {
  script::SourceManager sources;
  script::Diagnostics diagnostics;  // the script's and the shot's; print them with sources
  script::Program program;          // as written (shot->program() has the solved keys)
  mesh::EmbreeDevice device;
  std::unique_ptr<Shot> shot;       // null when the script itself has errors
};
std::unique_ptr<LoadedShot> loadShot(const std::string& script, const ResourceLimits& limits = {});

// The lights used when a script sets none: a key, a fill and a rim light (sun-like).
// Three-point lighting for a script without LIGHT, placed around the camera's view at `camera`.
render::Lighting defaultLighting(const render::Camera& camera);
// A LIGHT command as the renderer's light.
render::Light toRenderLight(const script::LightDecl& decl);

}  // namespace hf::shot
