// The shot stage's constructor and its steps' order, the REACH and AUTO_* solves and the objects'
// motions planned, and the per-frame update (prepareFrame). The hands are built in shot_hands.cpp,
// the objects, lights and camera in shot_scene.cpp.
#include "shot/shot.h"

#include "core/tbb_parallel_for.h"
#include "grasp/intersection.h"
#include "script/resolve.h"
#include "shot/shot_internal.h"
#include "skeleton/forward_kinematics.h"

#include <chrono>

namespace hf::shot {

Shot::Shot(const script::Program& program, mesh::EmbreeDevice& device, script::Diagnostics& diagnostics, bool skeletonView)
    : device_(device), program_(program), scene_(std::make_unique<render::Scene>(device, program.limits)) {
  // Motion blur: every instance and hand in the scene gets a time step per step of the SHUTTER.
  if (program_.shutter.blurs()) scene_->setTimeSteps(program_.shutter.steps);
  timeline_.emplace(program_);
  const std::vector<MaterialImages> materialImages = readMaterialImages(program, *scene_, diagnostics);
  const mesh::AssetPolicy assetPolicy{program.limits, program.assetFolders};
  // The id AOV's next value: the objects take theirs first, then each hand's skin and nails, then
  // the skeleton view (idNames_ lists them in that order).
  std::uint32_t objectId = 1;
  loadObjects(materialImages, assetPolicy, objectId, diagnostics);
  // The actor: a hand and arm for each side the script declares with HAND. A glTF hand is loaded
  // and placed first: the skeleton's hand on that side comes from its joints.
  const skeleton::Skeleton defaultSkeleton = skeleton::buildDefaultSkeleton(program);
  std::optional<hand::RiggedHand> rigged[2];
  std::optional<hand::SkinnedHand> skins[2];
  rigGltfHands(defaultSkeleton, assetPolicy, rigged, skins, diagnostics);
  buildActorSkeleton(rigged);
  buildHands(defaultSkeleton, rigged, materialImages, skeletonView, objectId, diagnostics);
  // The clips before the solvers: REACH, AUTO_* and GRASP solve from the pose the clip gives.
  importClips(defaultSkeleton, rigged, skins, assetPolicy, diagnostics);
  solveContacts(diagnostics);
  planObjectMotions();
  if (skeletonView) addSkeletonView(objectId);
  scene_->commit();
  checkCamera(diagnostics);
  buildLighting(diagnostics);
}

void Shot::solveContacts(script::Diagnostics& diagnostics) {
  if (program_.contacts.empty() && program_.reaches.empty() && program_.grasps.empty()) return;
  // The solvers deform single vertices with JLD whatever DEFORM says (the paper's method); in the
  // LBS, DQS and RIGID baselines the hands are bound with JLD for them alone.
  std::vector<jld::JldBinding> ownBindings;
  ownBindings.reserve(2);
  grasp::HandSurface surfaces[2];
  for (HandRig& hand : hands_) {
    grasp::HandSurface& surface = surfaces[static_cast<int>(hand.side)];
    const mesh::TriangleMesh& skin = hand.model.skin;
    if (program_.deform == script::DeformMode::Jld) {
      surface.binding = &hand.skin.jld;
    } else {
      ownBindings.push_back(jld::bindJld(skeleton_, hand.side, jointParameters_, initialFrames_, initialFlexion_, skin.positions));
      surface.binding = &ownBindings.back();
    }
    surface.rest = skin.positions;
    if (!hand.model.landmarks.empty()) {
      const hand::HandModel* model = &hand.model;
      surface.landmark = [model](const std::string& name) { return hand::findLandmark(*model, name); };
    }
  }
  // The solvers read the program and return their keys; the shot writes them into its own copy.
  // REACH first: it places the arm, from where the AUTO_* solves close the fingers.
  grasp::ReachSolution reached = grasp::solveReaches(program_, skeleton_, actor_, surfaces, objectModels_, diagnostics);
  grasp::applySolvedKeys(reached.keys, program_);
  reaches_ = std::move(reached.reaches);
  grasp::ContactSolution solution = grasp::solveContacts(program_, skeleton_, actor_, surfaces, objectModels_, diagnostics);
  grasp::applySolvedKeys(solution.keys, program_);
  timeline_.emplace(program_);  // with the solved keys
  contacts_ = std::move(solution.contacts);
  // GRASP last: it closes the digits from the pose REACH and AUTO_* left, and holds its object
  // (its holds are OBJECTS intervals, planned with the script's in planObjectMotions).
  // After a failed REACH or AUTO_* the pose a GRASP would close from is not the one meant: its
  // digits would be reported as never touching, an error that only repeats the first.
  if (program_.grasps.empty() || diagnostics.hasErrors()) return;
  grasp::GraspSkin skins[2];
  for (HandRig& hand : hands_) {
    grasp::GraspSkin& skin = skins[static_cast<int>(hand.side)];
    skin.indices = hand.model.skin.indices;
    if (program_.deform != script::DeformMode::Jld) continue;  // the baselines: JLD's own skin, as for AUTO_*
    skin.fingerContact = &hand.skin.fingerContact;
    skin.palmContact = &hand.skin.palmContact;
    skin.volumeRestore = &hand.skin.volumeRestore;
  }
  grasp::GraspSolution grasped = grasp::solveGrasps(program_, skeleton_, actor_, surfaces, skins, objectModels_, device_, diagnostics);
  grasp::applySolvedKeys(grasped.keys, program_);
  program_.attachments.insert(program_.attachments.end(), grasped.holds.begin(), grasped.holds.end());
  timeline_.emplace(program_);
  grasps_ = std::move(grasped.grasps);
  for (const grasp::ReachResult& again : grasped.reaches)
    for (grasp::ReachResult& reach : reaches_)
      if (reach.reach == again.reach) reach = again;
}

void Shot::planObjectMotions() {
  if (program_.attachments.empty()) return;
  grasp::PoseSampler sampler(program_, *timeline_, skeleton_, actor_);
  objectMotions_ = grasp::planObjectMotions(program_, sampler);
  for (std::size_t o = 0; o < objectMotions_.size(); ++o) objectsMove_ = objectsMove_ || (objectMotions_[o].moves() && objectInstances_[o] >= 0);
  // The contact-aware skin's surfaces of the objects that are ever held (refitted as they move).
  bool anySkin = false;
  for (const HandRig& hand : hands_) anySkin = anySkin || !hand.skin.contactSkin.pads.empty();
  if (!anySkin || !objectsMove_) return;
  heldSurfaces_.resize(objectMotions_.size());
  for (std::size_t o = 0; o < objectMotions_.size(); ++o) {
    if (!objectMotions_[o].moves() || objectInstances_[o] < 0) continue;
    grasp::Solid solid = grasp::makeSolid(objectModels_[o], objectWorld_[o]);
    if (solid.indices.empty()) continue;
    heldSurfaces_[o] = std::make_unique<grasp::SurfaceIndex>(device_, std::move(solid.positions), std::move(solid.indices), true);
  }
}

void Shot::gatherHeldSurfaces(double time) {
  heldNow_.clear();
  for (std::size_t o = 0; o < heldSurfaces_.size(); ++o) {
    if (!heldSurfaces_[o]) continue;
    bool held = false;
    for (const grasp::Hold& hold : objectMotions_[o].holds) held = held || (hold.start <= time && time <= hold.stop);
    if (!held) continue;
    // Placed exactly as check --contacts places it (grasp::makeSolid), so both see one surface.
    heldSurfaces_[o]->update(grasp::makeSolid(objectModels_[o], objectWorld_[o]).positions);
    heldNow_.push_back(heldSurfaces_[o].get());
  }
}

grasp::ContactSkinReport Shot::contactSkinReport(script::Side side) const {
  for (const HandRig& hand : hands_)
    if (hand.side == side) return hand.skin.contactReport;
  return {};
}

void Shot::prepareFrame(int frame, FrameTimings* timings) {
  using Clock = std::chrono::steady_clock;
  FrameTimings spent;
  Clock::time_point mark = Clock::now();
  // Adds the time since the last mark to `phase` (when timing) and moves the mark.
  auto lap = [&](double& phase) {
    if (!timings) return;
    const Clock::time_point now = Clock::now();
    phase += std::chrono::duration<double>(now - mark).count();
    mark = now;
  };
  if (timings) *timings = spent;
  if (hands_.empty() && skeletonMesh_ < 0 && !objectsMove_) return;
  // Without a SHUTTER one time, the frame's; with one, a time per step, the last step first so that
  // the shot is left posed at the shutter's open (step 0), which the shading reads.
  const std::vector<double> times = shutterTimes(frame);
  const bool blurred = times.size() > 1;
  std::vector<std::vector<Mat44f>> objectSteps(objectsMove_ ? objectMotions_.size() : 0, std::vector<Mat44f>(times.size()));
  for (std::size_t k = times.size(); k-- > 0;) {
    const double time = times[k];
    if (blurred) scene_->selectMotionStep(static_cast<int>(k));
    anim::samplePose(program_, *timeline_, time, pose_);
    skeleton::LocalToWorldJob fk;
    fk.skeleton = &skeleton_;
    fk.pose = &pose_;
    fk.actor = actor_;
    fk.worldFrames = worldFrames_;
    fk.verticalFlexion = verticalFlexion_;
    if (!fk.Run()) throw render::RenderError("internal error: forward kinematics refused its inputs");
    // The held objects placed first: the contact-aware skin meets them where they are at this time.
    for (std::size_t o = 0; o < objectSteps.size(); ++o) {
      if (!objectMotions_[o].moves()) continue;
      objectWorld_[o] = grasp::objectToWorldAt(objectMotions_[o], time, worldFrames_);
      objectSteps[o][k] = objectShapes_[o] * objectWorld_[o];
    }
    lap(spent.timelineAndFk);
    gatherHeldSurfaces(time);
    for (HandRig& hand : hands_) {
      if (program_.deform == script::DeformMode::Jld) {
        jld::JldPoseJob job{&skeleton_, &hand.skin.jld, &pose_, worldFrames_, verticalFlexion_, &jldPose_[static_cast<int>(hand.side)], tbbParallelFor};
        if (!job.Run()) throw render::RenderError("internal error: the JLD pose job refused its inputs");
      }
      deform(hand.model.skin, hand.skin);
      deform(hand.model.nails, hand.nails);
    }
    if (skeletonMesh_ >= 0) updateSkeletonMesh();
    lap(spent.deform);
  }
  if (blurred) scene_->selectMotionStep(-1);
  for (std::size_t o = 0; o < objectSteps.size(); ++o)
    if (objectMotions_[o].moves() && objectInstances_[o] >= 0) scene_->setInstanceMotion(objectInstances_[o], objectSteps[o]);
  scene_->commit();
  lap(spent.bvhUpdate);
  if (timings) *timings = spent;
}

std::unique_ptr<LoadedShot> loadShot(const std::string& script, const ResourceLimits& limits) {
  auto loaded = std::make_unique<LoadedShot>();
  loaded->program = script::loadScript(script, loaded->sources, loaded->diagnostics, limits);
  if (!loaded->diagnostics.hasErrors()) loaded->shot = std::make_unique<Shot>(loaded->program, loaded->device, loaded->diagnostics);
  return loaded;
}

std::string Shot::idLegend() const {
  std::string legend;
  for (const std::string& entry : idNames_) legend += (legend.empty() ? "" : " ") + entry;
  return legend;
}

}  // namespace hf::shot
