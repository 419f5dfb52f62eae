// deform_bench: the per-frame deformation of the default procedural hand skin, JLD against linear
// blend skinning and dual-quaternion skinning with four influences per vertex (the same weights),
// same mesh, same pose, same process.
//
// The mesh is hand::buildDefaultHand(RIGHT) with default options (its skin only); the pose is a
// fist (every finger K1 80, K2 100, K3 60 degrees of flexion, wrist flexion 20, elbow twisting 40).
// Forward kinematics runs once, before any timing: it is the same for both and part of neither.
//
//   BM_JldPose            jld::JldPoseJob alone: JLD's per-frame fixed cost (per joint and segment)
//   BM_JldPositions       JldPoseJob + JldDeformJob: JLD's deformed positions
//   BM_JldFrame           JldPoseJob + JldDeformJob + mesh::VertexNormalsJob: positions and the
//                         normals recomputed from them, what app::Shot does per frame in DEFORM JLD
//                         for a hand without normals of its own
//   BM_LbsPositions       jld::LbsDeformJob (bindLbsByDistance(..., 4)) without normals
//   BM_LbsFrame           LbsDeformJob with restNormals/normals (the skinning's own blended normals)
//   BM_DqsPositions       jld::DqsDeformJob (the same binding as LBS) without normals
//   BM_DqsFrame           DqsDeformJob with restNormals/normals (the skinning's own blended normals)
//   BM_JldFrameTransfer   BM_JldFrame + mesh::NormalTransferJob (the rest normals carried through):
//                         what Shot does in DEFORM JLD for the default hand (its field normals) and
//                         for a glTF hand with normals, but for the finger contact
//   BM_JldShotFrame       BM_JldFrameTransfer with jld::FingerContactJob, jld::PalmContactJob and
//                         jld::VolumeRestoreJob after the deformation: the
//                         whole of what Shot does per frame in DEFORM JLD for the default hand
//   BM_LbsShotFrame       LbsDeformJob without normals + VertexNormalsJob + NormalTransferJob: what
//                         Shot does per frame in DEFORM LBS (its normals follow the deformed surface)
// and, to see where JLD's time goes:
//   BM_JldDeformOnly      JldDeformJob alone (the pose computed once, outside the loop)
//   BM_VertexNormals      VertexNormalsJob alone on JLD's posed positions
//   BM_NormalTransfer     NormalTransferJob alone on JLD's posed positions and normals
//   BM_PalmContact        PalmContactJob alone on JLD's posed positions after the finger contact, copied in first
//   BM_VolumeRestore      VolumeRestoreJob alone on JLD's posed positions after both contacts, copied in first
//   BM_ContactSkin        grasp::ContactSkinJob + ContactSkinNormalsJob alone on BM_JldShotFrame's
//                         positions (copied in first), a 3 cm ball held pressed 1.5 mm into the fist's
//                         index knuckle: what Shot adds per frame for a held object (the ratio against
//                         BM_JldShotFrame is printed after the table)
//   BM_FingerContact      FingerContactJob alone on JLD's posed positions, copied in first (the fist
//                         presses digits together)
//   BM_JldOneInfluence    JldDeformJob on the vertices with one influence only (arm, fingers)
//   BM_JldMultiInfluence  JldDeformJob on the vertices with two or more (the palm's covering)
//   BM_Validate*          each job's Validate() alone (Run() calls it first, on one thread)
//   BM_ForwardKinematics  skeleton::LocalToWorldJob for the fist (not in any of the above)
// each at 1 and 2 TBB threads (tbb::global_control max_allowed_parallelism). Counters: ns/vertex
// (wall clock per frame / vertices of the variant) and items_per_second (vertices per second).
//
// After the table, a summary of JLD / LBS, JLD / DQS and DQS / LBS ratios at 1 and 2 threads from the program's own timed
// loops: every variant run once per round, rounds interleaved, median and best over the rounds
// (--ratio_rounds=N, default 41). --hand_cell_mm=X builds the hand at another level of detail
// (HandModelOptions::cellSize, e.g. 1.5 for the 333k-triangle close-up skin). --dump_frame=PATH writes
// JLD's shot frame (positions and normals) and exits, to compare two builds' output. See docs/benchmarks.md.
#include "anim/pose.h"
#include "core/tbb_parallel_for.h"
#include "grasp/contact_skin.h"
#include "jld/dqs.h"
#include "jld/finger_contact.h"
#include "jld/jld.h"
#include "jld/lbs.h"
#include "jld/palm_contact.h"
#include "jld/volume_restore.h"
#include "mesh/embree_device.h"
#include "mesh/mesh_analysis.h"
#include "mesh/primitives.h"
#include "hand/procedural_hand.h"
#include "script/joints.h"
#include "script/program.h"
#include "skeleton/forward_kinematics.h"
#include "skeleton/skeleton.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace hf;
using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// CPU time of the calling thread. At one TBB thread the jobs run entirely on the calling thread,
// so this is the work itself, not slowed down by other processes taking the core (time slicing).
double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The vertices of a JLD binding whose influence count satisfies a predicate, as a binding of their
// own (plain data: the same segments, parameters and influences, renumbered).
struct JldSubset {
  jld::JldBinding binding;
  std::vector<Vec3f> rest, out;
  std::vector<float> scratch;
};

template <typename Keep>
JldSubset subsetOf(const jld::JldBinding& full, const std::vector<Vec3f>& rest, Keep keep) {
  JldSubset s;
  s.binding.segments = full.segments;
  s.binding.parameters = full.parameters;
  s.binding.initialFlexion = full.initialFlexion;
  s.binding.offsets.assign(1, 0);
  for (std::size_t v = 0; v < full.vertexCount(); ++v) {
    const std::uint32_t begin = full.offsets[v], end = full.offsets[v + 1];
    if (!keep(end - begin)) continue;
    s.binding.influences.insert(s.binding.influences.end(), full.influences.begin() + begin, full.influences.begin() + end);
    s.binding.offsets.push_back(static_cast<std::uint32_t>(s.binding.influences.size()));
    s.rest.push_back(rest[v]);
  }
  s.out.resize(s.rest.size());
  s.binding.initialTurn = full.initialTurn;
  s.binding.knots = full.knots;
  jld::planBinding(s.binding);
  s.scratch.resize(jld::JldDeformJob::scratchSize(s.binding));
  return s;
}

// --hand_cell_mm=X: build the hand with HandModelOptions::cellSize = X mm instead of the default.
float gHandCellMm = 0;

// Everything built once: the hand, both bindings, the posed skeleton and the output arrays.
struct Fixture {
  script::Program program;  // default: the script's JOINT defaults (script/joints.h), no keys
  skeleton::Skeleton skeleton;
  hand::HandModel hand;
  std::vector<Mat44f> initialFrames, worldFrames, motions;
  std::vector<float> initialFlexion, verticalFlexion;
  anim::Pose fist;
  jld::JldBinding jld;
  jld::LbsBinding lbs;
  jld::FingerContactBinding contact;
  jld::PalmContactBinding palm;
  jld::VolumeRestoreBinding volume;
  std::vector<float> volumeScratch;
  std::vector<Vec3f> jldPressed;    // JLD's positions for the fist after both contacts
  // The contact-aware skin: a ball held against the fist, and the shot frame's positions it meets.
  mesh::EmbreeDevice device;
  std::unique_ptr<grasp::SurfaceIndex> ball;
  grasp::ContactSkinBinding contactSkin;
  std::vector<float> contactScratch, contactWeight;
  std::vector<Vec3f> jldShot, jldShotNormals;
  grasp::ContactSkinReport contactReport;
  std::vector<Vec3f> jldContacted;  // JLD's positions for the fist after the finger contact
  mesh::VertexTriangles adjacency;
  jld::JldPose jldPose;
  std::vector<Vec3f> jldDeformed;  // JLD's positions for the fist before the finger contact
  std::vector<Vec3f> jldPositions, jldNormals, faceScratch, lbsPositions, lbsNormals, dqsPositions, dqsNormals;
  std::vector<jld::DualQuaternion> dualMotions;
  // NormalTransferJob's inputs: each vertex's frame neighbour, the rest normals recomputed and the
  // rest normal's coordinates in its rest frame (computed once, like Shot does).
  std::vector<Vec3f> restComputedNormals, transferCoordinates;
  std::vector<std::uint32_t> neighbours;
  std::vector<float> jldScratch;
  JldSubset oneInfluence, multiInfluence;
  double handSeconds = 0, jldBindSeconds = 0, lbsBindSeconds = 0;
  float cellMm = 0;

  const mesh::TriangleMesh& skin() const { return hand.skin; }
  std::size_t vertexCount() const { return hand.skin.positions.size(); }

  bool forwardKinematics() {
    skeleton::LocalToWorldJob fk;
    fk.skeleton = &skeleton;
    fk.pose = &fist;
    fk.worldFrames = worldFrames;
    fk.verticalFlexion = verticalFlexion;
    return fk.Run();
  }
  jld::JldPoseJob poseJob() { return {&skeleton, &jld, &fist, worldFrames, verticalFlexion, &jldPose, tbbParallelFor}; }
  jld::JldDeformJob deformJob() { return {&jld, &jldPose, skin().positions, jldPositions, jldScratch, tbbParallelFor}; }
  mesh::VertexNormalsJob normalsJob() { return normalsJobOf(jldPositions, jldNormals); }
  mesh::VertexNormalsJob normalsJobOf(std::span<const Vec3f> positions, std::span<Vec3f> normals) {
    mesh::VertexNormalsJob job;
    job.positions = positions;
    job.indices = skin().indices;
    job.adjacency = &adjacency;
    job.faceScratch = faceScratch;
    job.normals = normals;
    return job;
  }
  mesh::NormalTransferJob transferJob() { return {jldPositions, neighbours, transferCoordinates, jldNormals}; }
  jld::FingerContactJob contactJob() { return {&contact, worldFrames, jldPositions, tbbParallelFor}; }
  // The contact on JLD's positions as the deformation left them (a copy of them first, so that each
  // run presses the same skin; the copy is a small part of the time).
  jld::PalmContactJob palmJob() { return {&palm, worldFrames, jldPositions, tbbParallelFor}; }
  bool palmAlone() {
    std::copy(jldContacted.begin(), jldContacted.end(), jldPositions.begin());
    return palmJob().Run();
  }
  jld::VolumeRestoreJob volumeJob() { return {&volume, &jldPose, jldPositions, volumeScratch, tbbParallelFor}; }
  bool volumeAlone() {
    std::copy(jldPressed.begin(), jldPressed.end(), jldPositions.begin());
    return volumeJob().Run();
  }
  bool contactSkinAlone() {
    std::copy(jldShot.begin(), jldShot.end(), jldPositions.begin());
    std::copy(jldShotNormals.begin(), jldShotNormals.end(), jldNormals.begin());
    const grasp::SurfaceIndex* held[] = {ball.get()};
    grasp::ContactSkinJob job{&contactSkin, held, worldFrames, jldPositions, contactScratch, tbbParallelFor};
    job.normalWeight = contactWeight;
    job.report = &contactReport;
    return job.Run() && grasp::ContactSkinNormalsJob{jldPositions, skin().indices, &adjacency, contactWeight, jldNormals, tbbParallelFor}.Run();
  }
  bool contactAlone() {
    std::copy(jldDeformed.begin(), jldDeformed.end(), jldPositions.begin());
    return contactJob().Run();
  }
  jld::DqsDeformJob dqsJob(bool withNormals) {
    if (!withNormals) return {&skeleton, &lbs, worldFrames, skin().positions, {}, dqsPositions, {}, dualMotions, tbbParallelFor};
    return {&skeleton, &lbs, worldFrames, skin().positions, skin().normals, dqsPositions, dqsNormals, dualMotions, tbbParallelFor};
  }
  jld::LbsDeformJob lbsJob(bool withNormals) {
    if (!withNormals) return {&skeleton, &lbs, worldFrames, skin().positions, {}, lbsPositions, {}, motions, tbbParallelFor};
    return {&skeleton, &lbs, worldFrames, skin().positions, skin().normals, lbsPositions, lbsNormals, motions, tbbParallelFor};
  }

  bool jldPositionsFrame() { return poseJob().Run() && deformJob().Run(); }
  bool jldFrame() { return jldPositionsFrame() && normalsJob().Run(); }
  bool jldFrameTransfer() { return jldFrame() && transferJob().Run(); }
  bool jldShotFrame() {
    return jldPositionsFrame() && contactJob().Run() && palmJob().Run() && volumeJob().Run() && normalsJob().Run() && transferJob().Run();
  }
  bool lbsShotFrame() {
    return lbsJob(false).Run() && normalsJobOf(lbsPositions, lbsNormals).Run() &&
           mesh::NormalTransferJob{lbsPositions, neighbours, transferCoordinates, lbsNormals}.Run();
  }

  Fixture() {
    using script::Finger;
    using script::JointKind;
    using script::Side;
    skeleton = skeleton::buildDefaultSkeleton(program);
    auto start = Clock::now();
    hand::HandModelOptions options;
    if (gHandCellMm > 0) options.cellSize = gHandCellMm * 0.001f;
    cellMm = options.cellSize * 1000.0f;
    hand = hand::buildDefaultHand(skeleton, Side::Right, options);
    handSeconds = secondsSince(start);

    const std::size_t joints = skeleton.size();
    initialFrames.resize(joints);
    initialFlexion.resize(joints);
    worldFrames.resize(joints);
    verticalFlexion.resize(joints);
    motions.resize(joints);
    dualMotions.resize(joints);
    {
      anim::Pose zero;
      skeleton::LocalToWorldJob fk;
      fk.skeleton = &skeleton;
      fk.pose = &zero;
      fk.worldFrames = initialFrames;
      fk.verticalFlexion = initialFlexion;
      if (!fk.Run()) fail("forward kinematics refused the rest pose");
    }
    // The script's defaults (script/joints.h): rounded knuckles and muscles on the fingers.
    std::vector<jld::JointParameters> parameters = jld::jointParameters(skeleton, program);

    start = Clock::now();
    jld = jld::bindJld(skeleton, Side::Right, parameters, initialFrames, initialFlexion, skin().positions);
    jldBindSeconds = secondsSince(start);
    start = Clock::now();
    lbs = jld::bindLbsByDistance(skeleton, Side::Right, skin().positions, 4);
    lbsBindSeconds = secondsSince(start);
    contact = jld::bindFingerContact(skeleton, Side::Right, skin().positions);
    palm = jld::bindPalmContact(skeleton, Side::Right, skin().positions, skin().indices);
    volume = jld::bindVolumeRestore(skeleton, Side::Right, jld, initialFrames, skin().positions, skin().indices);
    volumeScratch.resize(volume.scratchSize());
    adjacency = mesh::buildVertexTriangles(vertexCount(), skin().indices);

    // The fist.
    for (int f = 0; f < 5; ++f) {
      const Finger finger = static_cast<Finger>(f);
      fist[{Side::Right, JointKind::Knuckle1, finger}].flexion = radians(80.0f);
      fist[{Side::Right, JointKind::Knuckle2, finger}].flexion = radians(100.0f);
      fist[{Side::Right, JointKind::Knuckle3, finger}].flexion = radians(60.0f);
    }
    fist[{Side::Right, JointKind::Wrist, Finger::Index}].flexion = radians(20.0f);
    fist[{Side::Right, JointKind::Elbow, Finger::Index}].twisting = radians(40.0f);
    if (!forwardKinematics()) fail("forward kinematics refused the fist");

    jldPose = jld::allocatePose(jld, true);
    jldScratch.resize(jld::JldDeformJob::scratchSize(jld));
    jldPositions = skin().positions;
    jldNormals = skin().normals;
    lbsPositions = skin().positions;
    lbsNormals = skin().normals;
    dqsPositions = skin().positions;
    dqsNormals = skin().normals;
    faceScratch.resize(skin().triangleCount());
    restComputedNormals = skin().normals;
    if (!mesh::VertexNormalsJob{skin().positions, skin().indices, &adjacency, faceScratch, restComputedNormals}.Run())
      fail("the rest normals job refused its inputs");
    neighbours = mesh::normalTransferNeighbours(skin().positions, skin().indices);
    transferCoordinates = mesh::normalTransferCoordinates(skin().positions, neighbours, restComputedNormals, skin().normals);
    if (!jldFrameTransfer()) fail("the JLD jobs refused their inputs");
    jldDeformed = jldPositions;
    if (!contactJob().Run()) fail("the finger contact refused its inputs");
    jldContacted = jldPositions;
    if (!palmJob().Run()) fail("the palm contact refused its inputs");
    jldPressed = jldPositions;
    if (!lbsJob(true).Run()) fail("the LBS job refused its inputs");
    if (!dqsJob(true).Run()) fail("the DQS job refused its inputs");

    // A 3 cm ball 1.5 mm into the skin over the index's KNUCKLES2, along the joint's back (its frame's -z).
    if (!jldShotFrame()) fail("the JLD shot frame refused its inputs");
    jldShot = jldPositions;
    jldShotNormals = jldNormals;
    {
      const Mat44f& k2 = worldFrames[static_cast<std::size_t>(skeleton.find("RIGHT.INDEX.KNUCKLES2"))];
      const Vec3f at(k2[3][0], k2[3][1], k2[3][2]), out = -Vec3f(k2[2][0], k2[2][1], k2[2][2]).normalized();
      float reach = 0;
      for (const Vec3f& p : jldShot)
        if ((p - at).length() < 0.012f) reach = std::max(reach, (p - at) ^ out);
      constexpr float kRadius = 0.03f, kPress = 0.0015f;
      mesh::TriangleMesh sphere = mesh::makeSphere(kRadius);
      const Vec3f centre = at + out * (reach + kRadius - kPress);
      for (Vec3f& p : sphere.positions) p += centre;
      ball = std::make_unique<grasp::SurfaceIndex>(device, sphere.positions, sphere.indices);
    }
    contactSkin = grasp::bindContactSkin(jld, skin().indices);
    contactScratch.resize(contactSkin.scratchSize());
    contactWeight.resize(vertexCount());
    if (!contactSkinAlone() || contactReport.flattened == 0) fail("the contact skin did not meet the ball");
    jldPositions = jldShot;  // the shot frame as it was, for describe()
    jldNormals = jldShotNormals;

    oneInfluence = subsetOf(jld, skin().positions, [](std::uint32_t n) { return n == 1; });
    multiInfluence = subsetOf(jld, skin().positions, [](std::uint32_t n) { return n >= 2; });
  }

  [[noreturn]] static void fail(const char* what) {
    std::fprintf(stderr, "deform_bench: %s\n", what);
    std::exit(1);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// Facts about the run, in the benchmark's context block.
void describe() {
  Fixture& f = fixture();
  const std::size_t n = f.vertexCount();
  char text[256];
  std::snprintf(text, sizeof text, "%zu vertices, %zu triangles, cellSize %.2f mm%s (built in %.1f s)", n, f.skin().triangleCount(), f.cellMm,
                gHandCellMm > 0 ? " (--hand_cell_mm)" : " (default)", f.handSeconds);
  benchmark::AddCustomContext("skin", text);

  std::size_t counts[4] = {0, 0, 0, 0};  // vertices with 0, 1, 2, 3+ influences
  for (std::size_t v = 0; v < n; ++v) ++counts[std::min<std::uint32_t>(f.jld.offsets[v + 1] - f.jld.offsets[v], 3)];
  std::snprintf(text, sizeof text, "%.3f influences/vertex (0: %zu, 1: %zu, 2: %zu, 3+: %zu vertices), %zu segments, bound in %.2f s",
                static_cast<double>(f.jld.influences.size()) / static_cast<double>(n), counts[0], counts[1], counts[2], counts[3],
                f.jld.segments.segments.size(), f.jldBindSeconds);
  benchmark::AddCustomContext("jld binding", text);

  std::size_t nonZero = 0, used[5] = {0, 0, 0, 0, 0};
  for (std::size_t v = 0; v < n; ++v) {
    int k = 0;
    for (float w : f.lbs.weights[v]) k += w != 0.0f;
    nonZero += static_cast<std::size_t>(k);
    ++used[k];
  }
  std::snprintf(text, sizeof text, "4 slots, %.3f non-zero weights/vertex (1: %zu, 2: %zu, 3: %zu, 4: %zu vertices), bound in %.2f s",
                static_cast<double>(nonZero) / static_cast<double>(n), used[1], used[2], used[3], used[4], f.lbsBindSeconds);
  benchmark::AddCustomContext("lbs binding", text);

  // Same pose for all: how far each moved the skin, and how far apart JLD and LBS ended.
  double jldMove = 0, lbsMove = 0, dqsMove = 0, apart = 0, apartMax = 0;
  for (std::size_t v = 0; v < n; ++v) {
    jldMove += (f.jldPositions[v] - f.skin().positions[v]).length();
    lbsMove += (f.lbsPositions[v] - f.skin().positions[v]).length();
    dqsMove += (f.dqsPositions[v] - f.skin().positions[v]).length();
    const double d = (f.jldPositions[v] - f.lbsPositions[v]).length();
    apart += d;
    apartMax = std::max(apartMax, d);
  }
  std::snprintf(text, sizeof text, "mean displacement from rest JLD %.1f mm, LBS %.1f mm, DQS %.1f mm; JLD-LBS mean %.2f mm, max %.2f mm",
                1e3 * jldMove / static_cast<double>(n), 1e3 * lbsMove / static_cast<double>(n), 1e3 * dqsMove / static_cast<double>(n),
                1e3 * apart / static_cast<double>(n),
                1e3 * apartMax);
  benchmark::AddCustomContext("fist", text);
}

// ---------------------------------------------------------------------------------------------
// The variants. Each is one frame's work; `vertices` is what ns/vertex divides by.

struct Variant {
  const char* name;
  std::function<bool()> run;
  std::size_t vertices;
};

std::vector<Variant> variants() {
  Fixture& f = fixture();
  const std::size_t n = f.vertexCount();
  auto subsetJob = [](JldSubset& s) { return jld::JldDeformJob{&s.binding, &fixture().jldPose, s.rest, s.out, s.scratch, tbbParallelFor}; };
  return {
      {"BM_JldPose", [&f] { return f.poseJob().Run(); }, n},
      {"BM_JldPositions", [&f] { return f.jldPositionsFrame(); }, n},
      {"BM_JldFrame", [&f] { return f.jldFrame(); }, n},
      {"BM_LbsPositions", [&f] { return f.lbsJob(false).Run(); }, n},
      {"BM_LbsFrame", [&f] { return f.lbsJob(true).Run(); }, n},
      {"BM_DqsPositions", [&f] { return f.dqsJob(false).Run(); }, n},
      {"BM_DqsFrame", [&f] { return f.dqsJob(true).Run(); }, n},
      {"BM_JldFrameTransfer", [&f] { return f.jldFrameTransfer(); }, n},
      {"BM_JldShotFrame", [&f] { return f.jldShotFrame(); }, n},
      {"BM_LbsShotFrame", [&f] { return f.lbsShotFrame(); }, n},
      {"BM_JldDeformOnly", [&f] { return f.deformJob().Run(); }, n},
      {"BM_VertexNormals", [&f] { return f.normalsJob().Run(); }, n},
      {"BM_NormalTransfer", [&f] { return f.transferJob().Run(); }, n},
      {"BM_ContactSkin", [&f] { return f.contactSkinAlone(); }, n},
      {"BM_FingerContact", [&f] { return f.contactAlone(); }, n},
      {"BM_PalmContact", [&f] { return f.palmAlone(); }, n},
      {"BM_VolumeRestore", [&f] { return f.volumeAlone(); }, n},
      {"BM_JldOneInfluence", [&f, subsetJob] { return subsetJob(f.oneInfluence).Run(); }, f.oneInfluence.rest.size()},
      {"BM_JldMultiInfluence", [&f, subsetJob] { return subsetJob(f.multiInfluence).Run(); }, f.multiInfluence.rest.size()},
      {"BM_ValidateJldDeform", [&f] { return f.deformJob().Validate(); }, n},
      {"BM_ValidateVertexNormals", [&f] { return f.normalsJob().Validate(); }, n},
      {"BM_ValidateLbs", [&f] { return f.lbsJob(true).Validate(); }, n},
      {"BM_ValidateDqs", [&f] { return f.dqsJob(true).Validate(); }, n},
      {"BM_ForwardKinematics", [&f] { return f.forwardKinematics(); }, n},
  };
}

void runVariant(benchmark::State& state, const Variant& variant) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  if (!variant.run()) {  // warm-up (TBB workers started, pages touched), and a check
    state.SkipWithError("the job refused its inputs");
    return;
  }
  const auto start = Clock::now();
  for (auto _ : state) {
    benchmark::DoNotOptimize(variant.run());
    benchmark::ClobberMemory();
  }
  const double seconds = secondsSince(start);
  const double vertices = static_cast<double>(variant.vertices) * static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(vertices));
  state.counters["ns/vertex"] = 1e9 * seconds / vertices;
}

// ---------------------------------------------------------------------------------------------
// The ratio summary: the program's own timed loops, after the benchmark table.

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void printRatios(int rounds) {
  Fixture& f = fixture();
  const double n = static_cast<double>(f.vertexCount());
  const std::vector<Variant> all = variants();
  // Indices into `wanted`.
  enum { kPose, kJldPos, kJldFrame, kLbsPos, kLbsFrame, kDqsPos, kDqsFrame, kJldTransfer, kDeform, kNormals, kTransfer, kJldShot, kLbsShot, kContact, kPalm, kContactSkin, kCount };
  const char* wanted[kCount] = {"BM_JldPose",      "BM_JldPositions",  "BM_JldFrame",      "BM_LbsPositions",  "BM_LbsFrame",      "BM_DqsPositions",
                                "BM_DqsFrame",     "BM_JldFrameTransfer", "BM_JldDeformOnly", "BM_VertexNormals", "BM_NormalTransfer",
                                "BM_JldShotFrame", "BM_LbsShotFrame", "BM_FingerContact", "BM_PalmContact", "BM_ContactSkin"};
  std::vector<const Variant*> timed;
  for (const char* name : wanted)
    for (const Variant& v : all)
      if (std::strcmp(v.name, name) == 0) timed.push_back(&v);

  std::printf("\nJLD against LBS and DQS (4 influences, the same weights), %zu skin vertices, fist pose. Own timed loops: one\n"
              "frame of each variant per round, %d rounds interleaved; median and best (fastest) round:\n",
              f.vertexCount(), rounds);
  std::printf("%-18s %7s %12s %12s %12s %12s\n", "variant", "threads", "median ms", "median ns/v", "best ns/v", "cpu ns/v");
  struct Stats {
    double median[kCount], best[kCount], cpu[kCount];
  };
  std::vector<Stats> perThreads;
  for (int threads : {1, 2}) {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    std::vector<std::vector<double>> samples(timed.size()), cpuSamples(timed.size());
    for (const Variant* v : timed) v->run();  // warm-up
    for (int r = 0; r < rounds; ++r)
      for (std::size_t i = 0; i < timed.size(); ++i) {
        const double cpuStart = threadCpuSeconds();
        const auto start = Clock::now();
        const bool ok = timed[i]->run();
        samples[i].push_back(secondsSince(start));
        cpuSamples[i].push_back(threadCpuSeconds() - cpuStart);
        if (!ok) Fixture::fail("a job refused its inputs in the ratio loop");
      }
    Stats st{};
    for (std::size_t i = 0; i < timed.size(); ++i) {
      st.median[i] = median(samples[i]);
      st.best[i] = *std::min_element(samples[i].begin(), samples[i].end());
      st.cpu[i] = median(cpuSamples[i]);
      std::printf("%-18s %7d %12.3f %12.2f %12.2f", timed[i]->name + 3, threads, 1e3 * st.median[i], 1e9 * st.median[i] / n, 1e9 * st.best[i] / n);
      if (threads == 1) std::printf(" %12.2f", 1e9 * st.cpu[i] / n);
      std::printf("\n");
    }
    perThreads.push_back(st);
  }
  std::printf("\nRatios, time per frame (goal: JLD / LBS <= 2.0, positions+normals):\n");
  std::printf("%-8s %-11s %10s %10s %10s %10s %10s %10s %10s %10s\n", "", "", "JLD/LBS", "JLD/LBS", "JLD/DQS", "JLD/DQS", "DQS/LBS", "DQS/LBS",
              "JLD+tr/LBS", "shot");
  std::printf("%-8s %-11s %10s %10s %10s %10s %10s %10s %10s %10s\n", "threads", "from", "pos", "pos+norm", "pos", "pos+norm", "pos", "pos+norm",
              "pos+norm", "JLD/LBS");
  for (std::size_t t = 0; t < perThreads.size(); ++t) {
    const Stats& st = perThreads[t];
    auto row = [&](const char* from, const double* x) {
      std::printf("%-8zu %-11s %10.2f %10.2f %10.2f %10.2f %10.2f %10.2f %10.2f %10.2f\n", t + 1, from, x[kJldPos] / x[kLbsPos],
                  x[kJldFrame] / x[kLbsFrame], x[kJldPos] / x[kDqsPos], x[kJldFrame] / x[kDqsFrame], x[kDqsPos] / x[kLbsPos],
                  x[kDqsFrame] / x[kLbsFrame], x[kJldTransfer] / x[kLbsFrame], x[kJldShot] / x[kLbsShot]);
    };
    row("median", st.median);
    row("best", st.best);
    if (t == 0) row("thread cpu", st.cpu);
  }
  std::printf("(on a machine shared with other work, trust \"best\" and, at 1 thread, \"thread cpu\": other processes\n"
              " only ever slow a round down, and a long JLD frame is more likely to be interrupted than a short LBS one)\n");
  std::printf("(pos: JldPoseJob + JldDeformJob against LbsDeformJob / DqsDeformJob without normals; pos+norm: the same plus\n"
              " VertexNormalsJob against the LBS / DQS jobs with normals; JLD+tr: also NormalTransferJob, what shot::Shot runs\n"
              " per frame in DEFORM JLD for the default hand, whose field normals JLD carries through, and a glTF hand's;\n"
              " shot: what shot::Shot runs per frame, JLD with the finger and palm contacts and the normal transfer against LBS's\n"
              " positions with the same normals recomputed and carried through)\n");
  std::printf("\nWhere JLD's frame goes (share of JldFrame's median):\n");
  for (std::size_t t = 0; t < perThreads.size(); ++t) {
    const Stats& st = perThreads[t];
    std::printf("threads %zu: pose job %.1f%%, deform job %.1f%%, vertex normals %.1f%% (normal transfer, when run, another %.1f%%; the\n"
                "  finger contact %.1f%%, the palm contact %.1f%%)\n", t + 1,
                100 * st.median[kPose] / st.median[kJldFrame], 100 * st.median[kDeform] / st.median[kJldFrame],
                100 * st.median[kNormals] / st.median[kJldFrame], 100 * st.median[kTransfer] / st.median[kJldFrame],
                100 * st.median[kContact] / st.median[kJldFrame], 100 * st.median[kPalm] / st.median[kJldFrame]);
  }
  std::printf("The contact-aware skin on a held ball (%zu vertices flattened, %zu bulged, %zu pads) against the JLD shot frame\n"
              "  of the same pose: 1 thread %.3f ms = %.2fx (best %.2fx), 2 threads %.3f ms = %.2fx (best %.2fx)\n",
              f.contactReport.flattened, f.contactReport.bulged, f.contactReport.pads, 1e3 * perThreads[0].median[kContactSkin],
              perThreads[0].median[kContactSkin] / perThreads[0].median[kJldShot], perThreads[0].best[kContactSkin] / perThreads[0].best[kJldShot],
              1e3 * perThreads[1].median[kContactSkin], perThreads[1].median[kContactSkin] / perThreads[1].median[kJldShot],
              perThreads[1].best[kContactSkin] / perThreads[1].best[kJldShot]);
  std::printf("Two threads against one (medians): JLD frame %.2fx, LBS frame %.2fx, DQS frame %.2fx\n",
              perThreads[0].median[kJldFrame] / perThreads[1].median[kJldFrame], perThreads[0].median[kLbsFrame] / perThreads[1].median[kLbsFrame],
              perThreads[0].median[kDqsFrame] / perThreads[1].median[kDqsFrame]);
}

// --dump_frame=PATH: JLD's shot frame of the fist (positions, then normals, as raw floats) written
// to PATH, with no timing: two builds' files compare byte for byte (cmp) when their output is the same.
int dumpShotFrame(const char* path) {
  Fixture& f = fixture();
  if (!f.jldShotFrame()) Fixture::fail("the JLD shot frame refused its inputs");
  std::FILE* file = std::fopen(path, "wb");
  if (!file) Fixture::fail("cannot open the --dump_frame file");
  const bool ok = std::fwrite(f.jldPositions.data(), sizeof(Vec3f), f.jldPositions.size(), file) == f.jldPositions.size() &&
                  std::fwrite(f.jldNormals.data(), sizeof(Vec3f), f.jldNormals.size(), file) == f.jldNormals.size();
  if (std::fclose(file) != 0 || !ok) Fixture::fail("cannot write the --dump_frame file");
  std::printf("%zu vertices' positions and normals written to %s\n", f.jldPositions.size(), path);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // --ratio_rounds=N and --hand_cell_mm=X are ours; everything else goes to Google Benchmark.
  int rounds = 41;
  const char* dumpPath = nullptr;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (i > 0 && std::strncmp(argv[i], "--dump_frame=", 13) == 0) {
      dumpPath = argv[i] + 13;
      continue;
    }
    if (i > 0 && std::strncmp(argv[i], "--ratio_rounds=", 15) == 0) {
      rounds = std::max(1, std::atoi(argv[i] + 15));
      continue;
    }
    if (i > 0 && std::strncmp(argv[i], "--hand_cell_mm=", 15) == 0) {
      gHandCellMm = static_cast<float>(std::atof(argv[i] + 15));
      continue;
    }
    args.push_back(argv[i]);
  }
  std::string defaults[] = {"--benchmark_min_time=0.5"};  // flags on the command line come later and win
  for (std::string& flag : defaults) args.insert(args.begin() + 1, flag.data());
  argc = static_cast<int>(args.size());
  args.push_back(nullptr);
  argv = args.data();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;

  std::fprintf(stderr, "deform_bench: building the default hand and binding it (a few seconds)...\n");
  if (dumpPath) return dumpShotFrame(dumpPath);
  describe();
  static const std::vector<Variant> all = variants();
  for (const Variant& variant : all)
    benchmark::RegisterBenchmark(variant.name, [&variant](benchmark::State& state) { runVariant(state, variant); })
        ->ArgName("threads")
        ->Arg(1)
        ->Arg(2)
        ->UseRealTime()
        ->Unit(benchmark::kMicrosecond);
  benchmark::RunSpecifiedBenchmarks();
  printRatios(rounds);
  benchmark::Shutdown();
  return 0;
}
