// jld_measure: the JLD against linear blend skinning comparison of docs/jld.md, printed as the
// Markdown tables the doc shows, on the default hand (the script's JOINT defaults, LBS with
// distance weights) and on the WebXR generic hand (scenes/webxr-generic-hand/right.glb, LBS with
// the file's own weights). Not a timing: the shape measurements of the issue: (a) the index
// finger's enclosed volume change with all three joints flexed, (b) intersecting triangle pairs in
// the flexion creases, (c) the middle knuckle's thickness (joint centre to the back surface)
// relative to the rest pose.
//   jld_measure [detail-mm [hand.glb]]   (default 3, the default hand's; the WebXR asset)
#include "jld/jld.h"
#include "jld/dqs.h"
#include "jld/lbs.h"
#include "jld/metrics.h"
#include "jld/rigid.h"
#include "jld/volume_restore.h"
#include "hand/hand_rig.h"
#include "mesh/mesh_analysis.h"
#include "hand/procedural_hand.h"
#include "hand/skinned_gltf.h"
#include "script/parser.h"
#include "script/resolve.h"
#include "skeleton/forward_kinematics.h"

#include <cstdio>
#include <cstdlib>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

struct Frames {
  std::vector<Mat44f> world;
  std::vector<float> vertical;
};

Frames forwardKinematics(const skeleton::Skeleton& skeleton, const anim::Pose& pose) {
  Frames f{std::vector<Mat44f>(skeleton.size()), std::vector<float>(skeleton.size())};
  skeleton::LocalToWorldJob fk{&skeleton, &pose, Mat44f(), f.world, f.vertical};
  if (!fk.Run()) std::abort();
  return f;
}

Vec3f row(const Mat44f& m, int i) { return Vec3f(m[i][0], m[i][1], m[i][2]); }

// One hand's table: JLD, LBS and DQS (both on `lbsBinding`, named `lbsName` and `dqsName`) and
// the rigid covering of the right hand's `rest` mesh on `skeleton`, the index finger flexed at 45,
// 90 and 110 degrees; with `restoreVolume` also JLD followed by the volume restoring
// (jld/volume_restore.h), as a shot deforms the default hand.
int measure(const char* title, const skeleton::Skeleton& skeleton, const script::Program& program, const std::vector<Vec3f>& rest,
            const std::vector<std::uint32_t>& indices, const jld::LbsBinding& lbsBinding, const char* lbsName, const char* dqsName,
            std::span<const int> ownSegments = {}, bool restoreVolume = false) {
  const Frames initial = forwardKinematics(skeleton, anim::Pose{});
  const jld::JldBinding jldBinding =
      jld::bindJld(skeleton, Side::Right, jld::jointParameters(skeleton, program), initial.world, initial.vertical, rest, ownSegments);
  const jld::RigidBinding rigidBinding = jld::bindRigid(skeleton, Side::Right, rest);
  const jld::VolumeRestoreBinding volumeBinding = jld::bindVolumeRestore(skeleton, Side::Right, jldBinding, initial.world, rest, indices);
  std::vector<float> volumeScratch(volumeBinding.scratchSize());

  const int k1 = skeleton.jointOf({Side::Right, JointKind::Knuckle1, Finger::Index});
  const int k2 = skeleton.jointOf({Side::Right, JointKind::Knuckle2, Finger::Index});
  const std::vector<std::uint8_t> finger = jld::fingerTriangles(skeleton, Side::Right, Finger::Index, rest, indices);
  std::vector<std::vector<std::uint32_t>> creases;
  for (JointKind k : {JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3}) {
    const int j = skeleton.jointOf({Side::Right, k, Finger::Index});
    creases.push_back(jld::maskedTriangles(indices, jld::creaseTriangles(skeleton, Side::Right, j, rest, indices, 2.5f * skeleton.joints[static_cast<std::size_t>(j)].radius)));
  }
  // The knuckle's thickness: from the joint centre along the back's direction (the mean of the two
  // segments' dorsal axes, -z) to the outermost skin crossing.
  auto knuckle = [&](const Frames& f, const std::vector<Vec3f>& positions) {
    const Mat44f& j = f.world[static_cast<std::size_t>(k2)];
    const Mat44f& p = f.world[static_cast<std::size_t>(k1)];
    const Vec3f back = -(row(j, 2) + row(p, 2)).normalized();
    return jld::surfaceDistance(positions, indices, {}, row(j, 3), back);
  };
  const double restVolume = jld::regionVolume(rest, indices, finger, skeleton.joints[static_cast<std::size_t>(k1)].restPosition);
  const float restKnuckle = knuckle(initial, rest);

  std::printf("%s (%zu triangles); index finger rest volume %.2f cm^3, middle knuckle %.2f mm.\n\n", title, indices.size() / 3,
              restVolume * 1e6, restKnuckle * 1e3);
  std::printf("| flexion | covering | volume change | crease intersections | knuckle thickness |\n");
  std::printf("|---|---|---|---|---|\n");
  std::vector<Vec3f> out(rest.size());
  std::vector<Mat44f> motions(skeleton.size());
  std::vector<jld::DualQuaternion> dualMotions(skeleton.size());
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(jldBinding));
  for (float angle : {45.0f, 90.0f, 110.0f}) {
    anim::Pose pose;
    for (JointKind k : {JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3}) pose[{Side::Right, k, Finger::Index}].flexion = radians(angle);
    const Frames f = forwardKinematics(skeleton, pose);
    for (const char* mode : {"JLD", "JLD, volume restored", lbsName, dqsName, "rigid"}) {
      const bool restored = mode[0] == 'J' && mode[3] != 0;
      if (restored && !restoreVolume) continue;
      bool ok = false;
      if (mode[0] == 'J') {
        jld::JldPose jp = jld::allocatePose(jldBinding, true);
        ok = jld::JldPoseJob{&skeleton, &jldBinding, &pose, f.world, f.vertical, &jp}.Run() &&
             jld::JldDeformJob{&jldBinding, &jp, rest, out, scratch}.Run() &&
             (!restored || jld::VolumeRestoreJob{&volumeBinding, &jp, out, volumeScratch}.Run());
      } else if (mode[0] == 'L') {
        ok = jld::LbsDeformJob{&skeleton, &lbsBinding, f.world, rest, {}, out, {}, motions}.Run();
      } else if (mode[0] == 'D') {
        ok = jld::DqsDeformJob{&skeleton, &lbsBinding, f.world, rest, {}, out, {}, dualMotions}.Run();
      } else {
        ok = jld::RigidDeformJob{&skeleton, &rigidBinding, f.world, rest, {}, out, {}, motions}.Run();
      }
      if (!ok) return 1;
      const double volume = jld::regionVolume(out, indices, finger, row(f.world[static_cast<std::size_t>(k1)], 3));
      std::size_t crossings = 0;
      for (const std::vector<std::uint32_t>& crease : creases) crossings += mesh::selfIntersectingPairs(out, crease, 0.003);
      const float thickness = knuckle(f, out);
      std::printf("| %.0f | %s | %+.1f %% | %zu | %.0f %% |\n", angle, mode, 100.0 * (volume / restVolume - 1.0), crossings, 100.0f * thickness / restKnuckle);
    }
  }
  std::printf("\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const float detail = argc > 1 ? static_cast<float>(std::atof(argv[1])) : 3.0f;
  const char* assetPath = argc > 2 ? argv[2] : HF_SOURCE_DIR "/scenes/webxr-generic-hand/right.glb";
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  const script::Program program = script::resolveCommands(script::parseCommands(sources.addText("defaults.hf", ""), diagnostics), "defaults.hf", diagnostics);
  const skeleton::Skeleton skeleton = skeleton::buildDefaultSkeleton(program);
  hand::HandModelOptions options;
  options.cellSize = detail * 0.001f;
  const hand::HandModel hand = hand::buildDefaultHand(skeleton, Side::Right, options);
  char title[128];
  std::snprintf(title, sizeof title, "Default hand, DETAIL %.1f mm", detail);
  if (measure(title, skeleton, program, hand.skin.positions, hand.skin.indices, jld::bindLbsByDistance(skeleton, Side::Right, hand.skin.positions), "LBS", "DQS", {},
              true) != 0)
    return 1;

  // The skinned asset on the skeleton built from its own joints, against its own weights.
  try {
    const hand::RiggedHand rig = hand::rigSkinnedHand(hand::loadSkinnedGltf(assetPath), Side::Right, skeleton);
    const std::optional<skeleton::HandLayout> layouts[2] = {std::nullopt, rig.layout};
    const skeleton::Skeleton rigged = skeleton::buildSkeleton(program, layouts);
    // JLD binds each vertex to the segment of its largest weight, as the renderer does.
    return measure(assetPath, rigged, program, rig.mesh.positions, rig.mesh.indices, jld::bindLbsFromRig(rigged, rig), "LBS (file weights)",
                   "DQS (file weights)",
                   jld::segmentsOfLargestWeight(rigged, Side::Right, rig));
  } catch (const mesh::AssetError& e) {
    std::fprintf(stderr, "jld_measure: %s\n", e.what());
    return 1;
  }
}
