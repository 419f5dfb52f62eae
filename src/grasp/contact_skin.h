// The contact-aware skin (ours; neither the paper nor Blender has it): where the skin of a hand meets
// a held object, the pad flattens onto the object's surface instead of passing into it, and the skin
// round the contact bulges out so that each pad keeps its volume. Run on a hand's deformed skin after
// JLD, its contacts and the fingers' volume restoring, before the normals are made from the positions.
//
// Per frame, against the objects held at that frame (by either hand, from their OBJECTS intervals):
//   1. Flatten. Every skin vertex inside an object (ray parity, SurfaceIndex::inside; at most
//      kContactSkinMaxDepth deep) or closer to it than kContactSkinClearance moves to the nearest point of the object's surface, kContactSkinClearance
//      out along that facet's normal.
//   2. Lift. A skin triangle whose corners lie on a convex object is a chord of it: its inside dips
//      into the object by its sagitta (0.1 to 0.2 mm for a 6 mm triangle on the apple). Each flattened
//      vertex samples itself, the middles of its triangles' edges at it and their centroids; a sample
//      s inside the object by d lifts the vertex by (d + clearance) / b, b the sample's share of the
//      flattened corners (1 at the vertex, 1/2 or 1 at an edge's middle, 1/3 to 1 at a centroid), so
//      that the sample comes out. Two rounds.
//   3. Bulge. Each pad is the skin of one JLD segment (its vertices' own segment: a phalanx, one of
//      the palm's segments, the forearm): its volume is jld::regionVolume over its triangles (the
//      three corners in the pad) as cones from the middle of the segment (halfway between its joints):
//      a region's measure as check --mesh takes it, with the apex inside the pad's own stretch of
//      skin (from the proximal joint, as check --mesh has it, a crease's triangles facing the apex
//      count a pad pressed in as a gain). A pad the flattening touched gets back the volume it lost: its free vertices within
//      kContactSkinBulgeRadius of its flattened ones move out along their area-weighted normals (the
//      part pointing into the nearest held object taken off, so the bulge does not head for the
//      object) by h w (h at most 2 mm a round), w = 1 - smoothstep(d / kContactSkinBulgeRadius) with d the distance to the
//      nearest flattened vertex of the pad, h = lost volume / sum of w (A_v . direction) / 3 (A_v the
//      summed area vectors round v: the volume's first-order change). A bulge vertex that reaches an
//      object is flattened onto it. Three rounds (each measures the volume again), so a pad ends
//      within a fraction of a percent of its volume before the job.
//   4. Edges. An object's vertex or edge's middle poking through a pad's triangle between its
//      corners (a glass's rim, a cube's edge, a blade: no skin vertex inside it) pushes that
//      triangle's corners out along its normal, by their barycentric shares, until the skin over
//      the point lies the clearance outside it (pushOffEdges in the .cpp). Two rounds.
// A pad with a vertex deeper than kContactSkinPadCompression is left exactly as it came.
// A skin that touches no held object, and that no object's edge pokes through, is left exactly as
// it came (no vertex moved, nothing written). Not handled: an edge through a triangle whose corners
// lie on two pads (the seam between two phalanges' skins), and an object no hand holds (an apple
// resting against a palm before its OBJECTS interval).
//
// Every pass runs in parallel over vertices or over pads, each writing only its own vertices and
// reading what the pass before wrote; sums are per pad in its vertex order: the same bits for any
// ParallelFor.
//
// Includes within src/grasp run one way: contact_skin uses penetration (SurfaceIndex) and
// intersection (closestPointOnTriangle); no other grasp file includes contact_skin.h.
#pragma once

#include "core/math.h"
#include "core/parallel_for.h"
#include "grasp/penetration.h"
#include "jld/jld.h"
#include "mesh/mesh_analysis.h"

#include <cstdint>
#include <span>
#include <vector>

namespace hf::grasp {

// Metres. A flattened vertex is left this far out of the object's surface: ten times the touch
// tolerance, so that the skin lies on the object without being counted inside it.
inline constexpr float kContactSkinClearance = 1e-5f;
// Metres. How far round the flattened patch the skin bulges (a fingertip's pad is 10 to 15 mm across).
inline constexpr float kContactSkinBulgeRadius = 0.006f;
// Metres. A vertex deeper in an object than this is left where it is (a grasp that deep is wrong, and
// check --contacts reports it); it bounds the closest-point queries.
inline constexpr float kContactSkinMaxDepth = 0.01f;
// Metres. A pad with any vertex deeper in an object than this is left as it is, all of it: the
// soft tissue of a finger's pad over its bone is 4 to 5 mm thick, so an object sunk deeper is not
// pressing a pad but placed into the hand (an OBJECTS placement off by a centimetre), and laying
// such a pad's skin over the object would wrap the skin round it and hide it.
inline constexpr float kContactSkinPadCompression = 0.004f;
// Metres. The flattened vertices' normals are the flattened facets' own; the blend into the skin's
// own normals ends this far from the patch.
inline constexpr float kContactSkinNormalRadius = 0.002f;

// Bind-time data of one skin.
struct ContactSkinBinding {
  struct Pad {
    int segment = -1;                      // into the JLD binding's SegmentSet
    int apex = -1, end = -1;               // skeleton joints: the segment's proximal and distal ones; the
                                           // cones' apex is halfway between them
    std::vector<std::uint32_t> vertices;   // ascending
    std::vector<std::uint32_t> triangles;  // three vertex indices each: the triangles with all three in the pad
  };
  std::vector<Pad> pads;            // in segment order, those with at least one vertex
  std::vector<int> padOf;           // per vertex its pad, -1 for a vertex JLD did not bind
  mesh::VertexTriangles adjacency;  // of the skin's triangles
  std::vector<std::uint32_t> indices;  // the skin's triangles (three per triangle)
  std::size_t vertexCount() const { return padOf.size(); }
  // Floats of scratch ContactSkinJob needs: 13 per vertex, 3 per pad.
  std::size_t scratchSize() const { return 13 * padOf.size() + 3 * pads.size(); }
};

// From the JLD binding of the same skin (each vertex's own segment) and its triangles. An empty
// binding (no pad) when the arrays do not fit each other.
ContactSkinBinding bindContactSkin(const jld::JldBinding& jld, std::span<const std::uint32_t> indices);

// What one run did (all zero when the skin touches no held object).
struct ContactSkinReport {
  std::size_t flattened = 0;   // vertices moved onto an object (the bulge's that reached one included)
  std::size_t bulged = 0;      // vertices moved out round the contacts
  std::size_t pads = 0;        // pads touched
  std::size_t padsTooDeep = 0; // pads left as they are: some vertex deeper than kContactSkinPadCompression
  float deepestBefore = 0;     // metres: the deepest vertex inside an object before the job
  float largestVolumeChange = 0;  // the largest |V after / V before - 1| over the pads touched
  std::size_t edgePushed = 0;  // vertices pushed out by an object's edge or corner between them (4.)
};

// The per-frame job over caller-owned arrays (see the header comment). Run returns false, writing
// nothing, when the arrays do not fit the binding.
struct ContactSkinJob {
  const ContactSkinBinding* binding = nullptr;
  std::span<const SurfaceIndex* const> objects;  // the held objects, placed in the world for this frame
  std::span<const Mat44f> worldFrames;           // this frame's joints (the pads' apexes)
  std::span<Vec3f> positions;                    // in: the deformed skin; out: flattened and bulged
  std::span<float> scratch;                      // binding->scratchSize() floats
  ParallelFor parallelFor = nullptr;             // null: this thread
  // Out, optional (empty: not written): per vertex, how much its normal is to be the flattened
  // facets' own (1 on the patch, falling to 0 at kContactSkinNormalRadius from it): for
  // ContactSkinNormalsJob. Written whenever Run succeeds (all 0 when nothing touched).
  std::span<float> normalWeight;
  // Out, optional: per pad, V after / V before - 1 (0 for a pad not touched).
  std::span<float> padVolumeChange;
  ContactSkinReport* report = nullptr;  // out, optional
  bool Run() const;
};

// After the normals are made from the job's positions: the flattened vertices' normals become the
// area-weighted normals of their own facets (those lying on the object), blended by normalWeight, so
// the pad shades flat against the object. Vertices of weight 0 are not touched.
struct ContactSkinNormalsJob {
  std::span<const Vec3f> positions;            // the job's output
  std::span<const std::uint32_t> indices;      // the skin's triangles
  const mesh::VertexTriangles* adjacency = nullptr;  // of `indices` (seam-welded or not)
  std::span<const float> normalWeight;         // ContactSkinJob's
  std::span<Vec3f> normals;                    // in/out, one per vertex
  ParallelFor parallelFor = nullptr;
  bool Run() const;
};

}  // namespace hf::grasp
