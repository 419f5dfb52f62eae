// Joint-dependent Local Deformation (JLD): the paper's mapping of the hand surface onto the
// skeleton (Gourret, Magnenat Thalmann, Thalmann 1988, sections 3 to 6; DESIGN.md section 5).
// docs/jld.md describes the algorithm as implemented, with every parameter; the formulas, the
// reconstructed (*-marked) ones of DESIGN 5 among them, are in jld_formulas.h.
//
// Use:
//   1. once per hand, in the initial pose: bindJld(skeleton, side, parameters, initial frames,
//      initial vertical flexions, rest positions) -> JldBinding (plain data);
//   2. per frame: JldPoseJob (world frames of skeleton::LocalToWorldJob -> JldPose, per joint and
//      segment and the segments' basis samples, about 50 us), then JldDeformJob over the vertices;
//      or, for a few vertices (the AUTO_* solvers), JldPoseJob into a pose without samples (a few
//      us) and deformVertex, which computes only what its vertex needs.
// The jobs work on caller-owned outputs (allocatePose once, JldDeformJob::scratchSize) and allocate
// nothing in Run; they run their loops with the caller's ParallelFor (core/parallel_for.h; none: on
// the calling thread), and their results do not depend on it.
//
// Per vertex the binding keeps one or more influences, each a segment with a weight. Finger and arm
// vertices have one: their nearest segment (proximal assignment). A palm vertex also has the
// neighbouring palm segments it lies between (the two-segment covering): their weights form a
// partition of unity that is 1/2 - 1/2 exactly where two segments are equally near, so the palm
// is continuous across its segments (the paper's in-between areas 2, 5, 8; a vertex of the
// neighbour's areas 3, 6, 9 is the neighbour's own vertex). Each influence maps the vertex with
// its segment's coordinate basis (x the segment, y the area's interpolated normal, z = x cross y,
// y not necessarily perpendicular to x: that is what rounds a joint), and the weighted sum is the
// final vertex.
#pragma once

#include "anim/pose.h"
#include "core/math.h"
#include "core/parallel_for.h"
#include "jld/jld_formulas.h"
#include "jld/segments.h"
#include "hand/hand_rig.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <cstdint>
#include <span>
#include <vector>

namespace hf::jld {

// The animator's parameters of one joint (JOINT ... in the script; defaults in script/joints.h
// and docs/language.md).
// Each field is named as the setting's word in the script.
struct JointParameters {
  float inflation = 0;      // INFLATION: joint rounding amplitude (6.1); 0: no rounding
  // ROUNDING: the portion of the distal segment in the joint's area; the proximal segment's is 2/3 of it
  float rounding = static_cast<float>(script::kDefaultRounding);
  float muscle = 0;         // MUSCLE: muscle inflation amplitude (6.2) of the segment leaving the joint
  float musclePeak = static_cast<float>(script::kDefaultMusclePeak);  // MUSCLEPEAK: where along that segment the muscle peaks, (0, 1)
  float muscleExponents[2] = {2, 2};  // b1 below the peak, b2 above (Fig. 11's power curves; no setting)
  float maxAngle = 1.5708f;  // MAXANGLE (the flexion limit) in radians, > 0: FR = flexion / maxAngle
};

// Per skeleton joint: the Program's JOINT settings for animated joints, zero effects elsewhere.
std::vector<JointParameters> jointParameters(const skeleton::Skeleton& skeleton, const script::Program& program);

// Per pose, each segment's coordinate bases are computed exactly at kBasisSamples + 1 ratios R
// (kAreaSamples intervals in each of its three areas, so that no interval straddles an area's
// border, where the bases have a kink), for the back and for the palm side; a vertex takes its
// basis linearly interpolated between the two samples around its R. The same at bind time and per
// frame, so the rest pose is still exactly the identity and the surface still continuous; the
// vertices differ from evaluating the formulas at every vertex's own R by a few micrometres
// (docs/jld.md). It is what makes the per-vertex work a handful of multiply-adds.
inline constexpr int kAreaSamples = 16;
inline constexpr int kBasisSamples = 3 * kAreaSamples;

// Most influences a vertex keeps: its own segment and two in-between ones (docs/jld.md).
inline constexpr int kMaxInfluences = 6;

// One influence of a vertex: bind-time data for one segment's mapping. Everything that does not
// depend on the pose is computed here once.
struct Influence {
  std::uint16_t segment = 0;  // index into SegmentSet::segments
  std::uint16_t sample = 0;   // the basis samples around R: sample and sample + 1
  std::uint8_t area = 0;      // along the segment: 1 proximal joint, 2 distal joint, 3 buffer
  std::uint8_t palmSide = 0;  // uses the palm side's bases: internal (dot(S - Proj, y) <= 0 with
                              // the back's y) and not on the arm
  std::uint8_t distalEnd = 0; // areas 1 and 3: 0 (the proximal joint rounds it); area 2: 1
  float weight = 1;           // >= 0 (the first, the vertex's own segment, may be 0); sum 1
  float ratio = 0;            // R, the projection's ratio along the segment, clamped to [0, 1]
  float fraction = 0;         // where R lies between the two samples, in [0, 1]
  Vec3f coords{0, 0, 0};      // S - Proj in the initial basis (x, y, z)
  float roundY = 0;           // joint rounding's profile for c_y: (1 - t^2)^2 on the back in areas 1, 2
  float roundZ = 0;           // ... for c_z: (1 - t^2)^2 sin^2(2 phi) on the back in areas 1, 2, 0 on
                              // the palm side (phi: the bind-time angle between S - Proj and y; 6.1)
  float muscle = 0;           // muscle inflation's profile (Fig. 11) on the palm side, else 0
  float bell = 0;             // 4 R (1 - R) on the palm side (the fold guard), else 0
  // The crease contact (jld_formulas.h): the least signed distance the map keeps from P's and D's
  // bisecting planes (0, or the bind-time one where negative); formulas::kNoContact at an end with no joint.
  float contactP = formulas::kNoContact, contactD = formulas::kNoContact;
  // The round joint back (jld_formulas.h), at the elbow and the wrist: the vertex's thickness E
  // (its distance to this segment) and the push's weight at P and at D (formulas::kNoRoundBack:
  // none, at the other joints).
  float thickness = 0;
  float backWeightP = formulas::kNoRoundBack, backWeightD = formulas::kNoRoundBack;
  float pairLength[kMaxInfluences - 1] = {};      // initial virtual segment lengths to the
                                                  // vertex's earlier influences (F); -1 for two
                                                  // segments leaving one joint (F is always 1)
                                                  // and for pairs with the forearm (no virtual segment)
};

// The binding's influences laid out for the per-frame job (planBinding): structure of arrays in
// batches that share a segment, a side and a basis sample, so that the job's inner loop has the
// same two basis samples for a whole batch and vectorises (all of a batch's influences, whichever
// rank they have in their vertices: each vertex then sums its influences' slots in its own order);
// derived data, rebuilt from the influences by planBinding.
struct JldPlan {
  // Batch::features: the parts of the map a batch's loop computes. Without its bit a part is
  // skipped, where planBinding found that it leaves every slot of the batch as it is, bit for bit
  // (a round back weight of 0 at that end; every fold bell 0, so one cap for the batch).
  static constexpr std::uint8_t kRoundBackP = 1, kRoundBackD = 2, kFoldBells = 4;
  // The per-slot float arrays below (fraction to backD) hold kPadding entries past the last slot
  // (zeros, no slot's): a batch shorter than the vector loop's lanes is computed on the lanes from
  // its first slot, read in place past its end, and keeps its own (jld.cpp, mapBatchLanes).
  static constexpr std::size_t kPadding = 7;
  struct Batch {
    std::uint32_t begin = 0, end = 0;  // slots [begin, end)
    std::uint16_t segment = 0, sample = 0;
    std::uint8_t palmSide = 0;
    std::uint8_t features = 0;  // k* bits above
  };
  std::vector<Batch> batches;  // in slot order, covering every slot
  // One entry per slot: the vertex, and the Influence fields the job reads (the floats with
  // kPadding more).
  std::vector<std::uint32_t> vertex;
  std::vector<float> fraction, weight, cx, cy, cz, roundY, roundZ, muscle, bell, distal, contactP, contactD, thickness, backP,
      backD;
  std::vector<std::uint32_t> slotOf;        // per Influence (binding order): its slot
  std::vector<std::uint32_t> multiVertices;  // vertices whose palm thickness factor can change (two
                                             // influences on segments that move relative to each other)
  // Their pairs of influences with a virtual segment (section 4), multiVertices[i]'s in
  // [pairBegin[i], pairBegin[i + 1]) in the order the factor sums them (l, then k < l); per pair the
  // two influences' segments, ratios and weights, and the initial virtual length.
  std::vector<std::uint32_t> pairBegin;
  std::vector<std::uint16_t> pairSegmentK, pairSegmentL;
  std::vector<float> pairRatioK, pairRatioL, pairWeightK, pairWeightL, pairLength;
  std::vector<std::uint32_t> unboundVertices;
  // The thumb web (formulas::thumbWebArc): the vertices blended between segments that turn with the
  // thumb (Segment::turnsWithThumb) and others, and the skeleton joint the arc turns about (the
  // thumb's CMC; -1: none, and no web vertices).
  std::vector<std::uint32_t> webVertices;
  int webJoint = -1;
  std::size_t slotCount() const { return vertex.size(); }
};

struct JldBinding {
  SegmentSet segments;
  std::vector<JointParameters> parameters;  // per skeleton joint
  std::vector<float> initialFlexion;        // per skeleton joint: vertical flexion at bind time
  std::vector<float> initialTurn;           // per segment: the angle between its two modified
                                            // normals at bind time (the fold guard's zero)
  std::vector<float> knots;                 // per segment, kBasisSamples + 1: the sample ratios
  std::vector<std::uint32_t> offsets;       // per vertex + 1: its influences are [offsets[v], offsets[v+1])
  std::vector<Influence> influences;        // the vertex's primary (nearest) segment first
  JldPlan plan;                             // planBinding(*this): the job's layout of the influences
  float webSpan = 0;                        // the thumb web: its span (webSpan) at bind time, 0 without one
  std::size_t vertexCount() const { return offsets.empty() ? 0 : offsets.size() - 1; }
};

// (Re)builds binding.plan from its offsets and influences (bindJld does it; call it after editing
// the influences by hand).
void planBinding(JldBinding& binding);

// Binds rest positions (in the same space as initialFrames) to the skeleton of one side.
// initialFrames: world frames of the initial pose (skeleton::LocalToWorldJob), one per joint;
// initialFlexion: their vertical flexions (may be empty: all 0). Vertices with no segment of that
// side (a skeleton without one) are bound to nothing and stay where they are.
// ownSegments: empty, or per vertex the segment (an index into handSegments(skeleton, side)) the
// vertex belongs to, or -1: that vertex takes the nearest segment (proximal assignment). A skinned
// file's vertices come with one (segmentsOfLargestWeight); an index out of range counts as -1.
JldBinding bindJld(const skeleton::Skeleton& skeleton, script::Side side, std::vector<JointParameters> parameters,
                   std::span<const Mat44f> initialFrames, std::span<const float> initialFlexion,
                   std::span<const Vec3f> restPositions, std::span<const int> ownSegments = {});

// Per vertex of a rigged skinned file (hand::rigSkinnedHand, on the skeleton built from its
// layout), its segment for bindJld from its largest weight: the vertex goes to the finger whose bones
// its most weighted skin joint drives (RiggedHand::fingerOf; ties: the earlier influence), and within
// that finger (metacarpal and phalanges) to the nearest segment, so that along a finger the borders
// stay JLD's joint planes and the maps continuous. This keeps the file's word on which finger a
// vertex belongs to (the webbing, the thumb's base), where the nearest segment of all may be the
// neighbour's. -1 (the nearest of all segments) for vertices weighed most by the wrist or a joint of
// no finger, and for the file's unweighted vertices.
std::vector<int> segmentsOfLargestWeight(const skeleton::Skeleton& skeleton, script::Side side, const hand::RiggedHand& hand);

// Everything of one pose that the vertices need: per joint its joint basis and flexion ratio, per
// segment its ends, direction and normals. Plain data, filled by JldPoseJob.
struct JldPose {
  struct Joint {
    Vec3f position{0, 0, 0};
    Vec3f x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};  // the joint basis: mean direction, modified normal n_m
    float flexionRatio = 0;                     // FR in [0, 1]
  };
  struct BasisSample {
    Vec3f origin{0, 0, 0};  // the projection at that ratio
    Vec3f x{0, 1, 0}, y{0, 0, 1}, z{1, 0, 0};
  };
  struct SegmentFrame {
    Vec3f proximal{0, 0, 0}, distal{0, 0, 0};
    Vec3f x{0, 1, 0};                        // unit direction P -> D
    Vec3f normalP{0, 0, 1}, normalD{0, 0, 1};  // original normals n_o at P and at D
    // The joint bases at both ends as this segment uses them; the distal ones untwisted by the
    // proximal joint's twisting (see twist).
    Vec3f jointXP{0, 1, 0}, jointYP{0, 0, 1}, jointXD{0, 1, 0}, jointYD{0, 0, 1};
    float twist = 0;  // the proximal joint's twisting (radians), spread along the segment by R
    // The fold guard's largest |c_y| * 4 R (1 - R) of an internal vertex, before the palm side of
    // the segment would fold over itself (formulas::internalHeightLimit; not the paper's: docs/jld.md).
    float internalHeightLimit = formulas::kNoHeightLimit;
    float turn = 0;  // the angle between jointYP and jointYD (radians)
    // This pose's amplitudes: joint rounding at P and at D (INFLATION * FR), the muscle (MUSCLE * FR of P).
    float roundP = 0, roundD = 0, muscle = 0;
    // The crease contact's planes: through P and D, normal to their joint bases' x, these unit
    // normals pointing toward this segment (+x of P's, -x of D's).
    Vec3f contactNormalP{0, 1, 0}, contactNormalD{0, -1, 0};
  };
  std::vector<Joint> joints;          // per skeleton joint
  // The thumb web's first dorsal interosseous (formulas::thumbWebBulge): its bulge at this pose, a
  // share of the web's distance from the CMC joint at the profile's peak (0: none).
  float webBulge = 0;
  // ... and the share of its arc, from the CMC's own turn (formulas::thumbWebArcShare; 0: the chord).
  float webArc = 0;
  std::vector<SegmentFrame> segments;  // per SegmentSet segment
  // (segment * 2 + palm side) * (kBasisSamples + 1) + k: the bases at R = k / kBasisSamples.
  std::vector<BasisSample> samples;
};

// The thumb web's span in `pose`: the distance between the distal joints of the thumb's metacarpal
// `thumb` (a segment with a webPartner) and of its partner, the index's metacarpal (0 without one).
float webSpan(const JldPose& pose, const SegmentSet& set, std::size_t thumb);

// A JldPose sized for JldPoseJob's output with `binding` (caller-owned, reused frame after frame):
// per joint and per segment, and with `withSamples` the basis samples of every segment (most of
// the job's work, ~50 us for a hand), which JldDeformJob needs. Without them deformVertex and
// deformPoint compute the two samples each influence needs, with the same bits: what the AUTO_*
// solvers use for their few vertices.
JldPose allocatePose(const JldBinding& binding, bool withSamples);

struct JldPoseJob {
  const skeleton::Skeleton* skeleton = nullptr;
  const JldBinding* binding = nullptr;
  const anim::Pose* pose = nullptr;          // for the twisting angles
  std::span<const Mat44f> worldFrames;       // one per skeleton joint
  std::span<const float> verticalFlexion;    // one per skeleton joint, or empty (all 0)
  JldPose* out = nullptr;                    // sized by allocatePose(*binding, ...): its samples
                                             // are computed when it has them
  ParallelFor parallelFor = nullptr;         // the samples' loop over segments; null: this thread
  bool Validate() const;
  bool Run() const;
};

// The per-frame deformation of every bound vertex (the result does not depend on parallelFor or the
// thread count). Output positions; restPositions are only used for unbound vertices. `pose` needs
// its samples (allocatePose(*binding, true)).
struct JldDeformJob {
  const JldBinding* binding = nullptr;
  const JldPose* pose = nullptr;
  std::span<const Vec3f> restPositions;  // binding->vertexCount()
  std::span<Vec3f> positions;            // out, binding->vertexCount()
  std::span<float> scratch;              // caller-owned, scratchSize(*binding) floats
  ParallelFor parallelFor = nullptr;     // the loops over slots, batches, vertices; null: this thread
  // The batch loop on 8 lanes (AVX2) where the CPU has them, else on 4 (SSE2, baseline x86-64): the
  // same bits either way (the same operations on every lane, no fused multiply-add); false: always
  // on 4, for the tests that check it.
  bool wideVectors = true;
  static std::size_t scratchSize(const JldBinding& binding) { return 4 * binding.plan.slotCount() + binding.plan.pairLength.size(); }
  bool Validate() const;
  bool Run() const;
};

// One point bound as bindJld binds each vertex, its influences appended to `out`; `ownSegment`
// (>= 0) forces its proximal assignment, -1 takes the nearest segment. `initial` is the JldPose of
// the initial pose (JldPoseJob over bindJld's initial frames, with its samples; without them nothing
// is appended). For tests of continuity across
// area and segment borders, and for points that are not mesh vertices.
void bindPoint(const JldBinding& binding, const JldPose& initial, const Vec3f& rest, int ownSegment, std::vector<Influence>& out);

// A point bound by bindPoint, deformed (`rest` when it has no influence).
Vec3f deformPoint(const JldBinding& binding, const JldPose& pose, std::span<const Influence> influences, const Vec3f& rest);

// One vertex, computing only what it needs (the AUTO_* solvers). `rest` is its rest position
// (returned for an unbound vertex). Precondition: vertex < binding.vertexCount().
Vec3f deformVertex(const JldBinding& binding, const JldPose& pose, std::uint32_t vertex, const Vec3f& rest);

}  // namespace hf::jld
