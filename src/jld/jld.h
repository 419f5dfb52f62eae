// Joint-dependent Local Deformation (JLD): the paper's mapping of the hand surface onto the
// skeleton (Gourret, Magnenat Thalmann, Thalmann 1988, sections 3 to 6; DESIGN.md section 5).
// docs/jld.md describes the algorithm as implemented, with every parameter and the reconstructed
// formulas (the *-marked ones of DESIGN 5 live in one place: jld_formulas.h).
//
// Use:
//   1. once per hand, in the initial pose: bindJld(skeleton, side, parameters, initial frames,
//      initial vertical flexions, rest positions) -> JldBinding (plain data);
//   2. per frame: JldPoseJob (world frames of skeleton::LocalToWorldJob -> JldPose, per joint and
//      segment, a few microseconds), then JldDeformJob over the vertices (parallel, caller-owned
//      arrays, no allocation), or deformVertex for one vertex (the AUTO_* solvers).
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
#include "jld/segments.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <cstdint>
#include <span>
#include <vector>

namespace hf::jld {

// The animator's parameters of one joint (JOINT ... in the script; defaults in script/joints.h
// and docs/language.md).
struct JointParameters {
  float inflation = 0;      // joint rounding amplitude (6.1); 0: no rounding
  float proximity = 0.3f;   // ROUNDING: the portion of the distal segment in the joint's area;
                            // the proximal segment's area is 2/3 of it
  float muscle = 0;         // muscle inflation amplitude (6.2) of the segment leaving the joint
  float musclePeak = 0.4f;  // where along that segment the muscle peaks, (0, 1)
  float muscleExponents[2] = {2, 2};  // b1 below the peak, b2 above (Fig. 11's power curves)
  float maxFlexion = 1.5708f;  // radians, > 0: the flexion ratio FR = flexion / maxFlexion
};

// Per skeleton joint: the Program's JOINT settings for animated joints, zero effects elsewhere.
std::vector<JointParameters> jointParameters(const skeleton::Skeleton& skeleton, const script::Program& program);

// One influence of a vertex: bind-time data for one segment's mapping.
struct Influence {
  std::uint16_t segment = 0;  // index into SegmentSet::segments
  std::uint8_t area = 0;      // along the segment: 1 proximal joint, 2 distal joint, 3 buffer
  std::uint8_t external = 0;  // 1: the back (dot(S - Proj, y) > 0), 0: the palm side
  float weight = 1;           // > 0; a vertex's weights sum to 1
  float ratio = 0;            // R, the projection's ratio along the segment, clamped to [0, 1]
  float sinPhi2 = 0;          // sin^2 of the bind-time angle between S - Proj and y (6.1)
  Vec3f coords{0, 0, 0};      // S - Proj in the initial basis (x, y, z)
  Vec3f projection{0, 0, 0};  // Proj in the initial pose: the ends of the virtual segments (F)
};

struct JldBinding {
  SegmentSet segments;
  std::vector<JointParameters> parameters;  // per skeleton joint
  std::vector<float> initialFlexion;        // per skeleton joint: vertical flexion at bind time
  std::vector<std::uint32_t> offsets;       // per vertex + 1: its influences are [offsets[v], offsets[v+1])
  std::vector<Influence> influences;        // the vertex's primary (nearest) segment first
  std::size_t vertexCount() const { return offsets.empty() ? 0 : offsets.size() - 1; }
};

// Binds rest positions (in the same space as initialFrames) to the skeleton of one side.
// initialFrames: world frames of the initial pose (skeleton::LocalToWorldJob), one per joint;
// initialFlexion: their vertical flexions (may be empty: all 0). Vertices with no segment of that
// side (a skeleton without one) are bound to nothing and stay where they are.
JldBinding bindJld(const skeleton::Skeleton& skeleton, script::Side side, std::vector<JointParameters> parameters,
                   std::span<const Mat44f> initialFrames, std::span<const float> initialFlexion,
                   std::span<const Vec3f> restPositions);

// Everything of one pose that the vertices need: per joint its joint basis and flexion ratio, per
// segment its ends, direction and normals. Plain data, filled by JldPoseJob.
struct JldPose {
  struct Joint {
    Vec3f position{0, 0, 0};
    Vec3f x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};  // the joint basis: mean direction, modified normal n_m
    float flexionRatio = 0;                     // FR in [0, 1]
  };
  struct SegmentFrame {
    Vec3f proximal{0, 0, 0}, distal{0, 0, 0};
    Vec3f x{0, 1, 0};                        // unit direction P -> D
    Vec3f normalP{0, 0, 1}, normalD{0, 0, 1};  // original normals n_o at P and at D
    // The joint bases at both ends as this segment uses them; the distal ones untwisted by the
    // proximal joint's twisting (see twist).
    Vec3f jointXP{0, 1, 0}, jointYP{0, 0, 1}, jointXD{0, 1, 0}, jointYD{0, 0, 1};
    float twist = 0;  // the proximal joint's twisting (radians), spread along the segment by R
  };
  std::vector<Joint> joints;          // per skeleton joint
  std::vector<SegmentFrame> segments;  // per SegmentSet segment
};

struct JldPoseJob {
  const skeleton::Skeleton* skeleton = nullptr;
  const JldBinding* binding = nullptr;
  const anim::Pose* pose = nullptr;          // for the twisting angles
  std::span<const Mat44f> worldFrames;       // one per skeleton joint
  std::span<const float> verticalFlexion;    // one per skeleton joint, or empty (all 0)
  JldPose* out = nullptr;                    // resized on the first Run, reused after
  bool Validate() const;
  bool Run() const;
};

// The per-frame deformation of every bound vertex, parallel over vertices (the result does not
// depend on the thread count). Output positions; restPositions are only used for unbound vertices.
struct JldDeformJob {
  const JldBinding* binding = nullptr;
  const JldPose* pose = nullptr;
  std::span<const Vec3f> restPositions;  // binding->vertexCount()
  std::span<Vec3f> positions;            // out, binding->vertexCount()
  bool Validate() const;
  bool Run() const;
};

// One point bound as bindJld binds each vertex, its influences appended to `out`; `ownSegment`
// (>= 0) forces its proximal assignment, -1 takes the nearest segment. `initial` is the JldPose of
// the initial pose (JldPoseJob over bindJld's initial frames). For tests of continuity across
// area and segment borders, and for points that are not mesh vertices.
void bindPoint(const JldBinding& binding, const JldPose& initial, const Vec3f& rest, int ownSegment, std::vector<Influence>& out);

// A point bound by bindPoint, deformed (`rest` when it has no influence).
Vec3f deformPoint(const JldBinding& binding, const JldPose& pose, std::span<const Influence> influences, const Vec3f& rest);

// One vertex, computing only what it needs (the AUTO_* solvers). `rest` is its rest position
// (returned for an unbound vertex). Precondition: vertex < binding.vertexCount().
Vec3f deformVertex(const JldBinding& binding, const JldPose& pose, std::uint32_t vertex, const Vec3f& rest);

}  // namespace hf::jld
