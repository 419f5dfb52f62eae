// A shot: a resolved script with its assets loaded into a render scene, ready to render any frame.
// This is where the stages meet: script -> anim (timeline) -> model (assets) -> render.
#pragma once

#include "anim/pose.h"
#include "anim/timeline.h"
#include "jld/rigid.h"
#include "model/procedural_hand.h"
#include "skeleton/skeleton.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "script/diagnostics.h"
#include "script/program.h"

#include <memory>
#include <vector>

namespace hf::app {

class Shot {
 public:
  // Loads every object's asset into `device`'s scene. Asset problems are reported to `diagnostics`
  // at the script location that named the asset; check diagnostics.hasErrors() afterwards.
  // `skeletonView`: draw the actor as its skeleton (segments as cylinders, joints as spheres: the
  // paper's wire-frame view of the hand) instead of its skin.
  Shot(const script::Program& program, render::EmbreeDevice& device, script::Diagnostics& diagnostics, bool skeletonView = false);

  const script::Program& program() const { return program_; }
  const anim::Timeline& timeline() const { return timeline_; }
  const render::Scene& scene() const { return *scene_; }
  const std::vector<render::Light>& lights() const { return lights_; }

  // The camera at a frame, from the animated CAMERA tracks.
  render::Camera cameraAt(int frame) const;

  // Poses the actor for a frame: joint angles from the timeline, forward kinematics, the hands'
  // surfaces deformed and refitted in the scene. Call before rendering the frame.
  void prepareFrame(int frame);

  const skeleton::Skeleton& skeleton() const { return skeleton_; }
  std::span<const Mat44f> worldFrames() const { return worldFrames_; }

 private:
  // One side's hand and arm surface, bound to the skeleton.
  struct HandRig {
    script::Side side;
    model::HandModel model;
    jld::RigidBinding skinBinding, nailBinding;
    int skinMesh = -1, nailMesh = -1;
    std::vector<Vec3f> skinPositions, skinNormals, nailPositions, nailNormals;
  };
  void deform(HandRig& hand);
  void buildSkeletonMesh();
  void updateSkeletonMesh();

  const script::Program& program_;
  anim::Timeline timeline_;
  std::unique_ptr<render::Scene> scene_;
  std::vector<render::Light> lights_;
  skeleton::Skeleton skeleton_;
  Mat44f actor_;
  anim::Pose pose_;
  std::vector<Mat44f> worldFrames_;
  std::vector<Mat44f> motions_;  // scratch for the rigid covering, one per joint
  std::vector<HandRig> hands_;
  // Skeleton view: one mesh of a cylinder per segment and a sphere per joint, re-posed per frame.
  struct BonePart {
    int joint;        // the sphere's joint, or the cylinder's proximal joint
    int child;        // the cylinder's distal joint; -1 for a sphere
    float radius;
  };
  std::vector<BonePart> boneParts_;
  model::TriangleMesh boneTemplate_;        // unit parts, concatenated; see updateSkeletonMesh
  std::vector<int> bonePartOfVertex_;
  std::vector<Vec3f> bonePositions_, boneNormals_;
  int skeletonMesh_ = -1;
};

// The lights used when a script sets none: a key, a fill and a rim light (sun-like).
std::vector<render::Light> defaultLights();

}  // namespace hf::app
