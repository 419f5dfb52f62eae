// The shot stage's hands: the glTF hands rigged, the actor's skeleton, each hand built, bound for
// the DEFORM mode and added to the scene, deformed per frame; and the skeleton view's mesh.
#include "shot/shot.h"

#include "core/tbb_parallel_for.h"
#include "hand/hand_rig.h"
#include "hand/skinned_gltf.h"
#include "mesh/primitives.h"
#include "shot/shot_internal.h"
#include "skeleton/forward_kinematics.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

namespace hf::shot {

namespace {
// The renderer's skin and nail looks, applied to every hand before MATERIAL SKIN / NAILS.
void applyHandPresets(hand::HandModel& hand) {
  mesh::Material& skin = hand.skin.material;
  skin.shading = mesh::ShadingModel::Skin;
  skin.wrap = 0.35f;
  skin.subsurfaceColor = Color3f(1.0f, 0.45f, 0.35f);
  mesh::Material& nails = hand.nails.material;
  nails.baseColor = Color3f(0.85f, 0.66f, 0.62f);
  nails.metallic = 0.0f;
  nails.roughness = 0.25f;
  nails.shading = mesh::ShadingModel::Skin;  // a thin nail over skin: a little of the skin's glow
  nails.wrap = 0.15f;
  nails.subsurfaceColor = Color3f(1.0f, 0.6f, 0.55f);
}
}  // namespace

void Shot::rigGltfHands(const skeleton::Skeleton& defaultSkeleton, const mesh::AssetPolicy& assetPolicy,
                        std::optional<hand::RiggedHand> (&rigged)[2], std::optional<hand::SkinnedHand> (&skins)[2],
                        script::Diagnostics& diagnostics) const {
  for (int side = 0; side < 2; ++side) {
    const std::optional<script::HandDecl>& decl = program_.hands[side];
    if (!decl || decl->procedural) continue;
    try {
      hand::SkinnedHand skin = hand::loadSkinnedGltf(decl->file, assetPolicy);
      // RIG MAP lines naming a node the skin lacks: reported where they are written.
      std::vector<hand::RigMapping> mappings;
      bool mappingsOk = true;
      for (const script::RigMapping& m : program_.rigMappings) {
        if (static_cast<int>(m.joint.side) != side) continue;
        bool found = false;
        for (const hand::SkinJoint& joint : skin.joints) found = found || joint.name == m.node;
        if (!found) {
          diagnostics.error(m.loc, 3, "RIG MAP: " + decl->file.string() + " has no skin joint named '" + m.node + "'");
          mappingsOk = false;
        }
        mappings.push_back({m.joint, m.node});
      }
      if (!mappingsOk) continue;
      rigged[side] = hand::rigSkinnedHand(skin, static_cast<script::Side>(side), defaultSkeleton, mappings);
      for (const std::string& message : rigged[side]->messages) diagnostics.warning(decl->loc, 4, "HAND: " + message);
      if (!program_.clips.empty()) skins[side] = std::move(skin);  // only the clips read it again
    } catch (const std::exception& e) {
      // AssetError messages start with the file's path.
      diagnostics.error(decl->loc, 4, "HAND " + std::string(script::kSideNames[side]) + ": " + e.what());
    }
  }
}

void Shot::buildActorSkeleton(const std::optional<hand::RiggedHand> (&rigged)[2]) {
  std::optional<skeleton::HandLayout> layouts[2];
  for (int side = 0; side < 2; ++side)
    if (rigged[side]) layouts[side] = rigged[side]->layout;
  skeleton_ = skeleton::buildSkeleton(program_, layouts);
  actor_ = skeleton::actorTransform(program_);
  worldFrames_.resize(skeleton_.size());
  verticalFlexion_.resize(skeleton_.size());
  motions_.resize(skeleton_.size());
  dualMotions_.resize(skeleton_.size());
  jointParameters_ = jld::jointParameters(skeleton_, program_);
  initialFrames_.resize(skeleton_.size());
  initialFlexion_.resize(skeleton_.size());
  anim::Pose rest;
  skeleton::LocalToWorldJob fk;
  fk.skeleton = &skeleton_;
  fk.pose = &rest;
  fk.worldFrames = initialFrames_;
  fk.verticalFlexion = initialFlexion_;
  if (!fk.Run()) throw render::RenderError("internal error: forward kinematics refused the rest pose");
}

void Shot::buildHands(const skeleton::Skeleton& defaultSkeleton, const std::optional<hand::RiggedHand> (&rigged)[2],
                      const std::vector<MaterialImages>& materialImages, bool skeletonView, std::uint32_t& objectId,
                      script::Diagnostics& diagnostics) {
  for (int side = 0; side < 2; ++side) {
    const std::optional<script::HandDecl>& decl = program_.hands[side];
    if (!decl) continue;
    if (!decl->procedural && !rigged[side]) continue;  // its error is reported by rigGltfHands
    HandRig& hand = hands_.emplace_back();
    hand.side = static_cast<script::Side>(side);
    const bool hadNormals = makeHandModel(hand, *decl, defaultSkeleton, rigged[side]);
    bindHand(hand, rigged[side], hadNormals);
    // Digits curled into the palm are laid on its skin (the default hand; a glTF hand keeps its
    // fingertips as its own covering leaves them).
    if (program_.deform == script::DeformMode::Jld && !rigged[side])
      hand.skin.palmContact = jld::bindPalmContact(skeleton_, hand.side, hand.model.skin.positions, hand.model.skin.indices);
    findFingertips(hand);
    if (skeletonView) continue;  // bound for the solvers; the skeleton mesh stands in for the skin
    addHandToScene(hand, *decl, materialImages, objectId, diagnostics);
  }
}

bool Shot::makeHandModel(HandRig& hand, const script::HandDecl& decl, const skeleton::Skeleton& defaultSkeleton,
                         const std::optional<hand::RiggedHand>& rigged) const {
  bool hadNormals = false;  // a glTF hand with its own normals
  if (rigged) {
    hand.model.skin = rigged->mesh;
    // A skin tone for the file's plain grey; a textured hand keeps its own factor and texture.
    if (!hand.model.skin.material.baseColorTexture) hand.model.skin.material.baseColor = Color3f(0.78f, 0.60f, 0.50f);
    hadNormals = !hand.model.skin.normals.empty();
    if (!hadNormals) hand.model.skin.normals.assign(hand.model.skin.positions.size(), Vec3f(0, 1, 0));
    hand.fileWeights = jld::bindLbsFromRig(skeleton_, *rigged);
    // Its landmarks, found on its skin around its own joints (the default hand has its own).
    hand.model.landmarks = hand::placeLandmarks(hand.model.skin, skeleton_, hand.side);
  } else {
    hand::HandModelOptions options;
    options.cellSize = decl.detailMillimetres * 0.001f;
    // Built around the default skeleton: a default hand mirrors the RIGHT side's rest joints,
    // which are a glTF hand's when the other side is one (skeleton_ keeps the default layout on
    // this side, as defaultSkeleton has it on both).
    hand.model = hand::buildDefaultHand(defaultSkeleton, hand.side, options);
  }
  return hadNormals;
}

void Shot::bindHand(HandRig& hand, const std::optional<hand::RiggedHand>& rigged, bool hadNormals) {
  // A glTF hand's vertices go to the segment of their largest weight (the file's intent), not
  // simply the nearest one.
  const std::vector<int> ownSegments = rigged ? jld::segmentsOfLargestWeight(skeleton_, hand.side, *rigged) : std::vector<int>{};
  // The default hand's normals are its field's exact gradient: carried through JLD like a glTF
  // hand's authored ones, instead of recomputed from its triangles (facets and streaks).
  bindSurface(hand.skin, hand.model.skin, hand.side, hand.fileWeights ? &*hand.fileWeights : nullptr, !rigged.has_value() || hadNormals,
              ownSegments);
  bindSurface(hand.nails, hand.model.nails, hand.side);
  if (program_.deform == script::DeformMode::Jld) hand.skin.fingerContact = jld::bindFingerContact(skeleton_, hand.side, hand.model.skin.positions);
  // The default hand's fingers get back the volume their bent joints' chords and contacts lose (a
  // glTF hand's seams would need its welded adjacency: not bound).
  if (program_.deform == script::DeformMode::Jld && !rigged) {
    hand.skin.volumeRestore = jld::bindVolumeRestore(skeleton_, hand.side, hand.skin.jld, initialFrames_, hand.model.skin.positions,
                                                     hand.model.skin.indices);
    hand.skin.volumeScratch.resize(hand.skin.volumeRestore.scratchSize());
  }
  // The pads meet the held objects (only a script that holds one pays for the binding: an OBJECTS
  // interval, or a GRASP, whose hold is only known once it is solved, after the hands are built).
  if (program_.deform == script::DeformMode::Jld && program_.contactSkin && (!program_.attachments.empty() || !program_.grasps.empty())) {
    hand.skin.contactSkin = grasp::bindContactSkin(hand.skin.jld, hand.model.skin.indices);
    hand.skin.contactScratch.resize(hand.skin.contactSkin.scratchSize());
    hand.skin.contactNormalWeight.resize(hand.skin.contactSkin.vertexCount());
  }
}

void Shot::findFingertips(HandRig& hand) const {
  // The fingertips: the TIP landmarks (the vertex nearest each tip joint for a hand without).
  for (int f = 0; f < 5; ++f) {
    const std::string name = std::string(script::kFingerNames[static_cast<std::size_t>(f)]) + "_TIP";
    const long landmark = hand::findLandmark(hand.model, name);
    if (landmark >= 0) {
      hand.tips[f] = static_cast<std::uint32_t>(landmark);
      continue;
    }
    const int tipJoint = skeleton_.tipOf(hand.side, static_cast<script::Finger>(f));
    if (tipJoint < 0) continue;
    const Vec3f at = skeleton_.joints[static_cast<std::size_t>(tipJoint)].restPosition;
    float nearest = std::numeric_limits<float>::infinity();
    for (std::size_t v = 0; v < hand.model.skin.positions.size(); ++v) {
      const float d = (hand.model.skin.positions[v] - at).length();
      if (d < nearest) {
        nearest = d;
        hand.tips[f] = static_cast<std::uint32_t>(v);
      }
    }
  }
}

void Shot::addHandToScene(HandRig& hand, const script::HandDecl& decl, const std::vector<MaterialImages>& materialImages,
                          std::uint32_t& objectId, script::Diagnostics& diagnostics) {
  applyHandPresets(hand.model);
  bool materialsOk = true;
  for (std::size_t i = 0; i < program_.materials.size(); ++i) {
    const script::MaterialDecl& m = program_.materials[i];
    if (m.target == script::MaterialTarget::Object) continue;
    materialsOk = materialsOk && materialImages[i].ok;
    applyMaterial(m, materialImages[i], m.target == script::MaterialTarget::Skin ? hand.model.skin.material : hand.model.nails.material);
  }
  if (!materialsOk) return;  // its unreadable file is reported already
  try {
    const std::string sideName = hand.side == script::Side::Left ? "LEFT" : "RIGHT";
    // Cryptomatte: skin and nails one asset (the hand); the materials shared by both hands.
    idNames_.emplace_back(std::to_string(objectId) + "=" + sideName + ".SKIN");
    scene_->setCryptomatteNames(objectId, {sideName + ".SKIN", sideName + ".HAND", {"SKIN"}});
    hand.skin.mesh = scene_->addDeformableMesh(hand.model.skin, objectId++);
    if (!hand.model.nails.positions.empty()) {
      idNames_.emplace_back(std::to_string(objectId) + "=" + sideName + ".NAILS");
      scene_->setCryptomatteNames(objectId, {sideName + ".NAILS", sideName + ".HAND", {"NAILS"}});
      hand.nails.mesh = scene_->addDeformableMesh(hand.model.nails, objectId++);
    }
  } catch (const std::runtime_error& e) {  // render::RenderError or mesh::EmbreeError
    diagnostics.error(decl.loc, 4, std::string("HAND: ") + e.what());
  }
}

void Shot::addSkeletonView(std::uint32_t& objectId) {
  buildSkeletonMesh();
  if (!boneTemplate_.positions.empty()) {
    idNames_.emplace_back(std::to_string(objectId) + "=SKELETON");
    scene_->setCryptomatteNames(objectId, {"SKELETON", "SKELETON", {}});
    skeletonMesh_ = scene_->addDeformableMesh(boneTemplate_, objectId++);
  }
}

void Shot::bindSurface(Surface& surface, const mesh::TriangleMesh& rest, script::Side side, const jld::LbsBinding* fileWeights,
                       bool authoredNormals, std::span<const int> ownSegments) {
  switch (program_.deform) {
    case script::DeformMode::Jld:
      surface.jld = jld::bindJld(skeleton_, side, jointParameters_, initialFrames_, initialFlexion_, rest.positions, ownSegments);
      surface.jldScratch.resize(jld::JldDeformJob::scratchSize(surface.jld));
      jldPose_[static_cast<int>(side)] = jld::allocatePose(surface.jld, true);  // the skin's and the nails' are alike
      bindSurfaceNormals(surface, rest, authoredNormals);
      break;
    case script::DeformMode::Lbs:  // a glTF hand's own weights; distance weights for the default hand
    case script::DeformMode::Dqs:
      surface.lbs = fileWeights ? *fileWeights : jld::bindLbsByDistance(skeleton_, side, rest.positions);
      bindSurfaceNormals(surface, rest, authoredNormals);
      break;
    case script::DeformMode::Rigid: surface.rigid = jld::bindRigid(skeleton_, side, rest.positions); break;
  }
  surface.positions = rest.positions;
  surface.normals = rest.normals;
}

void Shot::bindSurfaceNormals(Surface& surface, const mesh::TriangleMesh& rest, bool authoredNormals) {
  // Seams welded: a glTF hand's texture seams must not show in its recomputed normals.
  surface.adjacency = mesh::buildVertexTriangles(rest.positions, rest.indices, rest.normals);
  surface.faceScratch.resize(rest.triangleCount());
  if (authoredNormals && rest.normals.size() == rest.positions.size()) {
    std::vector<Vec3f> restComputed = rest.normals;
    mesh::VertexNormalsJob restNormals{rest.positions, rest.indices, &surface.adjacency, surface.faceScratch, restComputed};
    if (!restNormals.Run()) throw render::RenderError("internal error: the rest normals job was refused");
    surface.neighbours = mesh::normalTransferNeighbours(rest.positions, rest.indices);
    surface.transferCoordinates = mesh::normalTransferCoordinates(rest.positions, surface.neighbours, restComputed, rest.normals);
  }
}

bool Shot::followSurface(const mesh::TriangleMesh& rest, Surface& surface) {
  mesh::VertexNormalsJob normals;
  normals.positions = surface.positions;
  normals.indices = rest.indices;
  normals.adjacency = &surface.adjacency;
  normals.faceScratch = surface.faceScratch;
  normals.normals = surface.normals;
  if (!surface.normals.empty() && !normals.Run()) return false;
  // The default hand's field normals or a glTF hand's own: carried through by the deformed facets,
  // not the facets' own.
  return surface.transferCoordinates.empty() ||
         mesh::NormalTransferJob{surface.positions, surface.neighbours, surface.transferCoordinates, surface.normals}.Run();
}

void Shot::deform(const mesh::TriangleMesh& rest, Surface& surface) {
  if (surface.mesh < 0) return;
  bool ok = false;
  switch (program_.deform) {
    case script::DeformMode::Jld: {
      jld::JldPose& pose = jldPose_[static_cast<int>(surface.jld.segments.side)];
      ok = jld::JldDeformJob{&surface.jld, &pose, rest.positions, surface.positions, surface.jldScratch, tbbParallelFor}.Run();
      // Digits the pose presses together meet on a plane instead of passing into each other.
      if (ok && !surface.fingerContact.phalanges.empty())
        ok = jld::FingerContactJob{&surface.fingerContact, worldFrames_, surface.positions, tbbParallelFor}.Run();
      // Digits curled into the palm lie on it (after the finger contact: the palm has the last word).
      if (ok && !surface.palmContact.phalanges.empty())
        ok = jld::PalmContactJob{&surface.palmContact, worldFrames_, surface.positions, tbbParallelFor}.Run();
      // The fingers' lost volume given back on their free skin (after the contacts, which it keeps).
      if (ok && !surface.volumeRestore.fingers.empty())
        ok = jld::VolumeRestoreJob{&surface.volumeRestore, &pose, surface.positions, surface.volumeScratch, tbbParallelFor}.Run();
      // The pads on a held object flatten onto it and bulge round it (last: the object has the last word).
      surface.contactReport = {};
      if (ok && !surface.contactSkin.pads.empty() && !heldNow_.empty()) {
        grasp::ContactSkinJob job{&surface.contactSkin, heldNow_, worldFrames_, surface.positions, surface.contactScratch, tbbParallelFor};
        job.normalWeight = surface.contactNormalWeight;
        job.report = &surface.contactReport;
        ok = job.Run();
      }
      // JLD moves vertices, not normals: they follow the deformed surface.
      ok = ok && followSurface(rest, surface);
      // The flattened pad shades with its own facets, which lie on the object.
      if (ok && surface.contactReport.flattened > 0 && !surface.normals.empty())
        ok = grasp::ContactSkinNormalsJob{surface.positions, rest.indices, &surface.adjacency, surface.contactNormalWeight, surface.normals,
                                          tbbParallelFor}.Run();
      break;
    }
    // The skinnings' blended normals disagree with their own deformed facets where the weights
    // blend (up to 90 degrees at a bent elbow), which saws the shadow terminator: their normals
    // too follow the deformed surface, as a DCC recomputes them after an armature.
    case script::DeformMode::Lbs:
      ok = jld::LbsDeformJob{&skeleton_, &surface.lbs, worldFrames_, rest.positions, {}, surface.positions, {}, motions_, tbbParallelFor}.Run();
      ok = ok && followSurface(rest, surface);
      break;
    case script::DeformMode::Dqs:
      ok = jld::DqsDeformJob{&skeleton_, &surface.lbs, worldFrames_, rest.positions, {}, surface.positions, {}, dualMotions_, tbbParallelFor}.Run();
      ok = ok && followSurface(rest, surface);
      break;
    case script::DeformMode::Rigid:
      ok = jld::RigidDeformJob{&skeleton_, &surface.rigid, worldFrames_, rest.positions, rest.normals, surface.positions, surface.normals, motions_}.Run();
      break;
  }
  if (!ok) throw render::RenderError("internal error: the hand's deformation job was refused");
  scene_->updateDeformableMesh(surface.mesh, surface.positions, surface.normals);
}

// Unit parts in joint-local coordinates: a cylinder along +y from 0 to 1 of radius 1, a sphere of
// radius 1; updateSkeletonMesh scales and places them with the posed joint frames.
void Shot::buildSkeletonMesh() {
  std::string sides[2] = {"LEFT.", "RIGHT."};
  for (std::size_t j = 1; j < skeleton_.size(); ++j) {
    const skeleton::SkeletonJoint& joint = skeleton_.joints[j];
    bool shown = false;
    for (int side = 0; side < 2; ++side) shown = shown || (program_.hands[side] && joint.name.rfind(sides[side], 0) == 0);
    if (!shown) continue;
    float radius = joint.name.find("SHOULDER") != std::string::npos || joint.name.find("ELBOW") != std::string::npos ? 0.012f : 0.004f;
    boneParts_.push_back({static_cast<int>(j), -1, radius * 1.5f});
    for (std::size_t c = j + 1; c < skeleton_.size(); ++c)
      if (skeleton_.joints[c].parent == static_cast<int>(j)) boneParts_.push_back({static_cast<int>(j), static_cast<int>(c), radius});
  }
  constexpr int kSides = 12;
  for (std::size_t part = 0; part < boneParts_.size(); ++part) {
    mesh::TriangleMesh unit = boneParts_[part].child < 0 ? mesh::makeSphere(1.0f, 12) : mesh::TriangleMesh{};
    if (boneParts_[part].child >= 0) {
      // An open tube is enough: the joint spheres cap it.
      for (int i = 0; i < kSides; ++i) {
        float a = 2 * kPi * static_cast<float>(i) / kSides;
        Vec3f n(std::cos(a), 0, std::sin(a));
        unit.positions.push_back(n + Vec3f(0, 0, 0));
        unit.positions.push_back(n + Vec3f(0, 1, 0));
        unit.normals.push_back(n);
        unit.normals.push_back(n);
      }
      for (int i = 0; i < kSides; ++i) {
        std::uint32_t a = 2 * i, b = 2 * i + 1, c = 2 * ((i + 1) % kSides), d = c + 1;
        unit.indices.insert(unit.indices.end(), {a, b, c, c, b, d});
      }
    }
    std::uint32_t base = static_cast<std::uint32_t>(boneTemplate_.positions.size());
    boneTemplate_.positions.insert(boneTemplate_.positions.end(), unit.positions.begin(), unit.positions.end());
    boneTemplate_.normals.insert(boneTemplate_.normals.end(), unit.normals.begin(), unit.normals.end());
    for (std::uint32_t index : unit.indices) boneTemplate_.indices.push_back(base + index);
    bonePartOfVertex_.insert(bonePartOfVertex_.end(), unit.positions.size(), static_cast<int>(part));
  }
  boneTemplate_.name = "skeleton";
  boneTemplate_.material.baseColor = Color3f(0.85f, 0.80f, 0.55f);
  boneTemplate_.material.roughness = 0.35f;
  bonePositions_ = boneTemplate_.positions;
  boneNormals_ = boneTemplate_.normals;
}

void Shot::updateSkeletonMesh() {
  for (std::size_t v = 0; v < boneTemplate_.positions.size(); ++v) {
    const BonePart& part = boneParts_[bonePartOfVertex_[v]];
    const Mat44f& frame = worldFrames_[part.joint];
    Vec3f origin(frame[3][0], frame[3][1], frame[3][2]);
    const Vec3f& p = boneTemplate_.positions[v];
    const Vec3f& n = boneTemplate_.normals[v];
    if (part.child < 0) {
      bonePositions_[v] = origin + p * part.radius;
      boneNormals_[v] = n;
      continue;
    }
    // Along the posed segment, with the joint frame's x and z across it.
    const Mat44f& childFrame = worldFrames_[part.child];
    Vec3f end(childFrame[3][0], childFrame[3][1], childFrame[3][2]);
    Vec3f x(frame[0][0], frame[0][1], frame[0][2]), z(frame[2][0], frame[2][1], frame[2][2]);
    Vec3f across = x * p.x + z * p.z;
    bonePositions_[v] = origin + (end - origin) * p.y + across * part.radius;
    boneNormals_[v] = across.normalized();
  }
  scene_->updateDeformableMesh(skeletonMesh_, bonePositions_, boneNormals_);
}

std::vector<Shot::HandView> Shot::hands() const {
  std::vector<HandView> out;
  for (const HandRig& hand : hands_) {
    HandView view{hand.side, hand.skin.positions.empty() ? std::span<const Vec3f>(hand.model.skin.positions) : std::span<const Vec3f>(hand.skin.positions),
                  &hand.model, {}, hand.nails.positions.empty() ? std::span<const Vec3f>(hand.model.nails.positions) : std::span<const Vec3f>(hand.nails.positions),
                  hand.skin.normals.empty() ? std::span<const Vec3f>(hand.model.skin.normals) : std::span<const Vec3f>(hand.skin.normals),
                  hand.skin.mesh >= 0};
    std::copy(std::begin(hand.tips), std::end(hand.tips), view.tips);
    out.push_back(view);
  }
  return out;
}

}  // namespace hf::shot
