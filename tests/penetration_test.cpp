// Penetration measured both ways (src/grasp/penetration.h): the hand's vertices in an object and the
// object's surface in the hand, against brute-force answers, at 1 and 2 threads; the nearest facet
// within a distance.
#include "grasp/intersection.h"
#include "grasp/penetration.h"
#include "grasp_test_support.h"
#include "hand/procedural_hand.h"
#include "mesh/embree_device.h"
#include "mesh/primitives.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;
using grasp::testing::prop;

namespace {

// A mesh's triangles moved by `at` (row vectors), as world positions and indices.
struct WorldMesh {
  std::vector<Vec3f> positions;
  std::vector<std::uint32_t> indices;
};
WorldMesh placed(const mesh::TriangleMesh& mesh, const Mat44f& at = Mat44f()) {
  WorldMesh out{{}, mesh.indices};
  for (const Vec3f& p : mesh.positions) out.positions.push_back(transformPoint(at, p));
  return out;
}
grasp::SurfaceIndex indexOf(mesh::EmbreeDevice& device, const WorldMesh& mesh) { return grasp::SurfaceIndex(device, mesh.positions, mesh.indices); }

// The default right hand at rest (straight fingers), DETAIL 6 as the shipped grasp scripts.
const hand::HandModel& restHand() {
  static const hand::HandModel hand = [] {
    hand::HandModelOptions options;
    options.cellSize = 0.006f;
    return hand::buildDefaultHand(skeleton::buildDefaultSkeleton(script::Program{}), Side::Right, options);
  }();
  return hand;
}
Vec3f landmark(const char* name) { return restHand().skin.positions[static_cast<std::size_t>(hand::findLandmark(restHand(), name))]; }

// The independent answer: the deepest of `samples` inside the closed surface `solid`, by brute
// force (every triangle's distance; the generalised winding number), refined by a fine grid round
// the best sample over the face it lies on. `nearby`: the triangles that can be nearest to any
// sample (all of them if empty).
struct Deepest {
  float depth = 0;
  Vec3f point{0.0f};
};
float bruteDistance(const WorldMesh& solid, const std::vector<std::uint32_t>& nearby, const Vec3f& p) {
  float best = std::numeric_limits<float>::infinity();
  for (std::uint32_t t : nearby)
    best = std::min(best, grasp::pointTriangleDistance(p, solid.positions[solid.indices[3 * t]], solid.positions[solid.indices[3 * t + 1]],
                                                       solid.positions[solid.indices[3 * t + 2]]));
  return best;
}
// The triangles of `solid` with a corner in `box`.
std::vector<std::uint32_t> trianglesIn(const WorldMesh& solid, const Imath::Box3f& box) {
  std::vector<std::uint32_t> out;
  for (std::uint32_t t = 0; t < solid.indices.size() / 3; ++t)
    for (int k = 0; k < 3; ++k)
      if (box.intersects(solid.positions[solid.indices[3 * t + k]])) {
        out.push_back(t);
        break;
      }
  return out;
}
// Samples every `step` metres over the parallelogram origin + s u + t v (s, t in [0, 1]).
void sampleFace(const Vec3f& origin, const Vec3f& u, const Vec3f& v, float step, std::vector<Vec3f>& out) {
  const int nu = std::max(1, static_cast<int>(std::ceil(u.length() / step))), nv = std::max(1, static_cast<int>(std::ceil(v.length() / step)));
  for (int i = 0; i <= nu; ++i)
    for (int j = 0; j <= nv; ++j) out.push_back(origin + u * (static_cast<float>(i) / nu) + v * (static_cast<float>(j) / nv));
}
Deepest bruteDeepest(const std::vector<Vec3f>& samples, const WorldMesh& solid, const std::vector<std::uint32_t>& nearby) {
  const grasp::Solid whole{solid.positions, solid.indices, {}};
  std::vector<std::pair<float, std::size_t>> byDistance;
  for (std::size_t i = 0; i < samples.size(); ++i) byDistance.push_back({bruteDistance(solid, nearby, samples[i]), i});
  std::sort(byDistance.begin(), byDistance.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [d, i] : byDistance)
    if (grasp::windingNumber(whole, samples[i]) > 0.5) return {d, samples[i]};
  return {};
}

// A box's six faces as parallelograms (origin, u, v), in the world.
struct Face {
  Vec3f origin, u, v;
};
std::vector<Face> boxFaces(Vec3f size, const Mat44f& at) {
  std::vector<Face> faces;
  const Vec3f h = size * 0.5f;
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {-1.0f, 1.0f}) {
      Vec3f origin = -h, u(0.0f), v(0.0f);
      origin[axis] = sign * h[axis];
      u[(axis + 1) % 3] = size[(axis + 1) % 3];
      v[(axis + 2) % 3] = size[(axis + 2) % 3];
      const Vec3f o = transformPoint(at, origin);
      faces.push_back({o, transformPoint(at, origin + u) - o, transformPoint(at, origin + v) - o});
    }
  return faces;
}

// Every 0.01 mm within 0.1 mm of `point` over the faces it lies on.
std::vector<Vec3f> refinedSamples(const std::vector<Face>& faces, const Vec3f& point) {
  std::vector<Vec3f> out;
  for (const Face& f : faces) {
    const Vec3f u = f.u.normalized(), v = f.v.normalized();
    if (std::abs((point - f.origin) ^ (u % v).normalized()) > 1e-6f) continue;
    for (int i = -10; i <= 10; ++i)
      for (int j = -10; j <= 10; ++j) {
        const Vec3f p = point + u * (1e-5f * i) + v * (1e-5f * j);
        const float s = (p - f.origin) ^ u, t = (p - f.origin) ^ v;
        if (s >= 0 && s <= f.u.length() && t >= 0 && t <= f.v.length()) out.push_back(p);
      }
  }
  return out;
}

Imath::Box3f grown(Imath::Box3f box, float by) {
  box.min -= Vec3f(by);
  box.max += Vec3f(by);
  return box;
}

// The independent answer for a box against the skin: the box's faces sampled every `step` metres
// within `region` (where they can be inside), the skin's triangles within `reach` of it tried for
// each sample, then the faces sampled finer round the deepest sample.
Deepest bruteDeepestOfBox(Vec3f size, const Mat44f& at, const Imath::Box3f& region, float step, const WorldMesh& skin, float reach) {
  std::vector<Vec3f> samples;
  for (const Face& f : boxFaces(size, at)) {
    std::vector<Vec3f> all;
    sampleFace(f.origin, f.u, f.v, step, all);
    for (const Vec3f& p : all)
      if (region.intersects(p)) samples.push_back(p);
  }
  const std::vector<std::uint32_t> nearby = trianglesIn(skin, grown(region, reach));
  const Deepest coarse = bruteDeepest(samples, skin, nearby);
  if (coarse.depth <= 0) return coarse;
  const Deepest refined = bruteDeepest(refinedSamples(boxFaces(size, at), coarse.point), skin, nearby);
  return refined.depth > coarse.depth ? refined : coarse;
}

// Both ways, and the same at 1 and 2 threads.
struct TwoWay {
  std::vector<grasp::VertexDepth> handInObject;
  grasp::SurfaceDepth objectInHand;
};
TwoWay measure(mesh::EmbreeDevice& device, const WorldMesh& hand, const WorldMesh& object) {
  const grasp::SurfaceIndex handIndex = indexOf(device, hand), objectIndex = indexOf(device, object);
  return {grasp::verticesInside(objectIndex, hand.positions), grasp::surfaceInside(objectIndex, handIndex)};
}
void expectSameAtOneAndTwoThreads(mesh::EmbreeDevice& device, const WorldMesh& hand, const WorldMesh& object) {
  TwoWay results[2];
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    results[threads - 1] = measure(device, hand, object);
  }
  ASSERT_EQ(results[0].handInObject.size(), results[1].handInObject.size());
  for (std::size_t i = 0; i < results[0].handInObject.size(); ++i) {
    EXPECT_EQ(results[0].handInObject[i].vertex, results[1].handInObject[i].vertex);
    EXPECT_EQ(results[0].handInObject[i].depth, results[1].handInObject[i].depth);
  }
  EXPECT_EQ(results[0].objectInHand.facets, results[1].objectInHand.facets);
  EXPECT_EQ(results[0].objectInHand.depth, results[1].objectInHand.depth);
  EXPECT_EQ(results[0].objectInHand.facet, results[1].objectInHand.facet);
}

Mat44f placedAt(const Vec3f& at, float degreesAboutZ = 0) {
  Mat44f m;
  m.setEulerAngles(Vec3f(0, 0, degreesAboutZ * static_cast<float>(M_PI) / 180.0f));
  m[3][0] = at.x;
  m[3][1] = at.y;
  m[3][2] = at.z;
  return m;
}

TEST(Penetration, ABladeThroughAFingerIsReportedAtItsTrueDepth) {
  // A 1.5 mm blade (30 x 30 mm) across the straight middle finger at its middle phalanx, its edge
  // 7.6 mm in from the pad (the finger's palmar side faces +X at rest).
  mesh::EmbreeDevice device;
  const WorldMesh skin = placed(restHand().skin);
  const Vec3f pad = landmark("MIDDLE_PAD2");
  const float edge = pad.x - 0.0076f;
  const Vec3f size(0.03f, 0.0015f, 0.03f);
  const Mat44f at = placedAt(Vec3f(edge + 0.015f, pad.y, pad.z));
  const WorldMesh blade = placed(mesh::makeBox(size), at);
  const TwoWay found = measure(device, skin, blade);
  // The independent answer: the blade's faces sampled every 0.1 mm where they can be inside (from
  // the edge to 1 mm past the pad), then every 0.01 mm round the deepest sample.
  Imath::Box3f region(Vec3f(edge - 1e-4f, pad.y - 0.001f, pad.z - 0.0151f), Vec3f(pad.x + 0.001f, pad.y + 0.001f, pad.z + 0.0151f));
  const Deepest truth = bruteDeepestOfBox(size, at, region, 1e-4f, skin, 0.012f);
  ASSERT_GT(truth.depth, 0.007f);
  EXPECT_NEAR(found.objectInHand.depth, truth.depth, 1e-4f);
  EXPECT_LE(found.objectInHand.depth, truth.depth + 2e-5f);  // a point of the blade, never above the truth
  EXPECT_GT(found.objectInHand.facets, 0u);
  // The skin's vertices inside the blade are at most half its thickness from its surface: the
  // measure that under-reported the cut.
  ASSERT_FALSE(found.handInObject.empty());
  for (const grasp::VertexDepth& v : found.handInObject) EXPECT_LE(v.depth, 0.00075f + 1e-6f);
  expectSameAtOneAndTwoThreads(device, skin, blade);
  float vertexDepth = 0;
  for (const grasp::VertexDepth& v : found.handInObject) vertexDepth = std::max(vertexDepth, v.depth);
  std::printf("blade: two-way %.4f mm, independent %.4f mm, vertices %.4f mm\n", found.objectInHand.depth * 1e3, truth.depth * 1e3, vertexDepth * 1e3);
}


TEST(Penetration, ABoxEdgeInTheSkinIsReportedAtItsTrueDepth) {
  // A 3 cm cube turned 45 degrees about z, its edge (along z) 0.73 mm into the back of the hand
  // (which faces -X at rest) where the back is highest along the edge (it rises toward the index:
  // there, at the cube's end). The skin's surface along the edge by bisection of the winding
  // number, every millimetre.
  mesh::EmbreeDevice device;
  const WorldMesh skin = placed(restHand().skin);
  const grasp::Solid whole{skin.positions, skin.indices, {}};
  const Vec3f back = landmark("BACK_CENTER");
  Vec3f highest(std::numeric_limits<float>::infinity());
  for (int mm = -15; mm <= 15; ++mm) {
    float out = back.x - 0.01f, in = back.x + 0.005f;
    const float y = back.y, z = back.z + 0.001f * mm;
    ASSERT_LT(grasp::windingNumber(whole, Vec3f(out, y, z)), 0.5);
    ASSERT_GT(grasp::windingNumber(whole, Vec3f(in, y, z)), 0.5);
    for (int step = 0; step < 24; ++step) {
      const float mid = 0.5f * (out + in);
      (grasp::windingNumber(whole, Vec3f(mid, y, z)) > 0.5 ? in : out) = mid;
    }
    if (out < highest.x) highest = Vec3f(out, y, z);
  }
  const Vec3f edgeAt = highest + Vec3f(0.00073f, 0, 0);
  const Vec3f size(0.03f);
  const Mat44f at = placedAt(Vec3f(edgeAt.x - 0.015f * std::sqrt(2.0f), back.y, back.z), 45);
  const WorldMesh cube = placed(mesh::makeBox(size), at);
  const TwoWay found = measure(device, skin, cube);
  // The independent answer, over the cube's faces within 5 mm of the highest point (elsewhere the
  // back falls away: the edge is shallower).
  const Imath::Box3f region(Vec3f(highest.x - 5e-5f, edgeAt.y - 0.001f, std::max(edgeAt.z - 0.005f, back.z - 0.0151f)),
                            Vec3f(edgeAt.x + 1e-4f, edgeAt.y + 0.001f, std::min(edgeAt.z + 0.005f, back.z + 0.0151f)));
  const Deepest truth = bruteDeepestOfBox(size, at, region, 5e-5f, skin, 0.01f);
  EXPECT_NEAR(truth.depth, 0.00073f, 5e-5f);  // the back is nearly flat there
  EXPECT_NEAR(found.objectInHand.depth, truth.depth, 1e-4f);
  EXPECT_LE(found.objectInHand.depth, truth.depth + 2e-5f);
  // The deepest point is on the edge; the skin's vertices inside the cube lie shallower.
  EXPECT_NEAR(found.objectInHand.point.x, edgeAt.x, 1e-5f);
  float vertexDepth = 0;
  for (const grasp::VertexDepth& v : found.handInObject) vertexDepth = std::max(vertexDepth, v.depth);
  EXPECT_LT(vertexDepth, found.objectInHand.depth);
  expectSameAtOneAndTwoThreads(device, skin, cube);
  std::printf("edge: two-way %.4f mm, independent %.4f mm, vertices %.4f mm\n", found.objectInHand.depth * 1e3, truth.depth * 1e3, vertexDepth * 1e3);
}

TEST(Penetration, NailsAreCheckedBothWays) {
  // A slab whose face lies 0.3 mm below the most dorsal point of the nails (the back faces -X).
  mesh::EmbreeDevice device;
  const WorldMesh nails = placed(restHand().nails);
  ASSERT_FALSE(nails.indices.empty());
  std::uint32_t top = 0;
  for (std::uint32_t v = 0; v < nails.positions.size(); ++v)
    if (nails.positions[v].x < nails.positions[top].x) top = v;
  const Vec3f p = nails.positions[top];
  const WorldMesh slab = placed(mesh::makeBox(Vec3f(0.01f, 0.01f, 0.01f)), placedAt(Vec3f(p.x + 0.0003f - 0.005f, p.y, p.z)));
  const TwoWay found = measure(device, nails, slab);
  ASSERT_FALSE(found.handInObject.empty());
  float deepest = 0;
  std::uint32_t vertex = 0;
  for (const grasp::VertexDepth& v : found.handInObject)
    if (v.depth > deepest) {
      deepest = v.depth;
      vertex = v.vertex;
    }
  EXPECT_EQ(vertex, top);
  EXPECT_NEAR(deepest, 0.0003f, 1e-6f);  // a vertex's depth: exactly its distance to the face
  EXPECT_GT(found.objectInHand.depth, 0.0f);  // the slab's face inside the nail shell
  EXPECT_LE(found.objectInHand.depth, 0.0003f + 1e-6f);
  // And nothing from a slab 0.3 mm clear of the nail.
  const WorldMesh clear = placed(mesh::makeBox(Vec3f(0.01f, 0.01f, 0.01f)), placedAt(Vec3f(p.x - 0.0003f - 0.005f, p.y, p.z)));
  const TwoWay none = measure(device, nails, clear);
  EXPECT_TRUE(none.handInObject.empty());
  EXPECT_EQ(none.objectInHand.facets, 0u);
  EXPECT_EQ(none.objectInHand.depth, 0.0f);
}

TEST(Penetration, AnObjectSunkIntoATableIsReportedBothWays) {
  // A 3 cm ball 4 mm into a table 4 cm thick (top at y = 0.5); a box 2.5 mm into it.
  mesh::EmbreeDevice device;
  const WorldMesh table = placed(mesh::makeBox(Vec3f(0.5f, 0.04f, 0.4f)), placedAt(Vec3f(0.3f, 0.48f, 0.3f)));
  const WorldMesh ball = placed(mesh::makeSphere(0.03f), placedAt(Vec3f(0.3f, 0.526f, 0.3f)));
  const grasp::SurfaceIndex tableIndex = indexOf(device, table), ballIndex = indexOf(device, ball);
  const grasp::SurfaceDepth ballInTable = grasp::surfaceInside(ballIndex, tableIndex), tableInBall = grasp::surfaceInside(tableIndex, ballIndex);
  EXPECT_NEAR(ballInTable.depth, 0.004f, 2e-5f);  // its bottom pole
  EXPECT_NEAR(ballInTable.point.y, 0.496f, 2e-5f);
  EXPECT_GT(ballInTable.facets, 0u);
  // The table's top under the ball's centre is 26 mm from it, 4 mm inside its surface (less the
  // tessellation's flattening).
  EXPECT_NEAR(tableInBall.depth, 0.004f, 1e-4f);
  EXPECT_GT(tableInBall.facets, 0u);
  const WorldMesh box = placed(mesh::makeBox(Vec3f(0.05f, 0.05f, 0.05f)), placedAt(Vec3f(0.2f, 0.5225f, 0.3f)));
  const grasp::SurfaceIndex boxIndex = indexOf(device, box);
  const grasp::SurfaceDepth boxInTable = grasp::surfaceInside(boxIndex, tableIndex);
  EXPECT_NEAR(boxInTable.depth, 0.0025f, 1e-6f);  // its bottom face, flat in the table: found at once
  EXPECT_GE(boxInTable.facets, 2u);
}

TEST(Penetration, ObjectsMerelyTouchingOrNearAreNotPenetrations) {
  mesh::EmbreeDevice device;
  const WorldMesh table = placed(mesh::makeBox(Vec3f(0.5f, 0.04f, 0.4f)), placedAt(Vec3f(0.3f, 0.48f, 0.3f)));
  const grasp::SurfaceIndex tableIndex = indexOf(device, table);
  auto none = [&](const WorldMesh& object, const char* what) {
    const grasp::SurfaceIndex objectIndex = indexOf(device, object);
    for (const grasp::SurfaceDepth& d : {grasp::surfaceInside(objectIndex, tableIndex), grasp::surfaceInside(tableIndex, objectIndex)}) {
      EXPECT_EQ(d.facets, 0u) << what;
      EXPECT_EQ(d.depth, 0.0f) << what;
    }
    EXPECT_TRUE(grasp::verticesInside(tableIndex, object.positions).empty()) << what;
    EXPECT_TRUE(grasp::verticesInside(objectIndex, table.positions).empty()) << what;
  };
  // The apple standing on the table (its lowest point at its origin), a ball resting on it, a box
  // lying flat on it, a box beside it face to face.
  const mesh::Model apple = prop("apple.glb");
  none(placed(apple.meshes[0], placedAt(Vec3f(0.3f, 0.5f, 0.3f))), "apple");
  none(placed(mesh::makeSphere(0.03f), placedAt(Vec3f(0.3f, 0.53f, 0.3f))), "ball");
  none(placed(mesh::makeBox(Vec3f(0.05f, 0.05f, 0.05f)), placedAt(Vec3f(0.2f, 0.525f, 0.3f))), "box on it");
  none(placed(mesh::makeBox(Vec3f(0.05f, 0.04f, 0.05f)), placedAt(Vec3f(0.575f, 0.48f, 0.3f))), "box beside it");
  // The hand 1 mm from a ball: nothing either way.
  const WorldMesh skin = placed(restHand().skin);
  const Vec3f pad = landmark("MIDDLE_PAD2");
  const WorldMesh ball = placed(mesh::makeSphere(0.02f, 96), placedAt(pad + Vec3f(0.021f, 0, 0)));
  const TwoWay near = measure(device, skin, ball);
  EXPECT_TRUE(near.handInObject.empty());
  EXPECT_EQ(near.objectInHand.facets, 0u);
  // ...and 0.5 mm into it, a little.
  const WorldMesh pressed = placed(mesh::makeSphere(0.02f, 96), placedAt(pad + Vec3f(0.0195f, 0, 0)));
  const TwoWay in = measure(device, skin, pressed);
  EXPECT_GT(in.objectInHand.depth, 0.0003f);
  EXPECT_LT(in.objectInHand.depth, 0.0006f);
}

TEST(Penetration, InsideAgreesWithTheWindingNumberAndCrossingsAreStrict) {
  // On the apple (a glTF mesh) and the glass (a cup: its air is outside), on a grid of points.
  mesh::EmbreeDevice device;
  for (const char* name : {"apple.glb", "glass.glb"}) {
    const mesh::Model m = prop(name);
    const grasp::Solid solid = grasp::makeSolid(m, Mat44f());
    const grasp::SurfaceIndex index(device, solid.positions, solid.indices);
    int tested = 0, insideCount = 0;
    for (float x = -0.05f; x <= 0.05f; x += 0.0043f)
      for (float y = -0.01f; y <= 0.1f; y += 0.0047f)
        for (float z = -0.05f; z <= 0.05f; z += 0.0051f) {
          const Vec3f p(x, y, z);
          if (index.closest(p).distance < 1e-4f) continue;
          const bool inside = grasp::windingNumber(solid, p) > 0.5;
          EXPECT_EQ(index.inside(p), inside) << name << " " << x << " " << y << " " << z;
          ++tested;
          insideCount += inside;
        }
    EXPECT_GT(insideCount, 100) << name;
    EXPECT_GT(tested - insideCount, 100) << name;
    // The closest point: the brute-force distance and facet.
    for (const Vec3f& p : {Vec3f(0.07f, 0.03f, 0.01f), Vec3f(0.001f, 0.04f, -0.002f), Vec3f(0, -0.02f, 0)}) {
      float d = 0;
      const long facet = grasp::nearestFacet(solid, p, &d);
      EXPECT_FLOAT_EQ(index.closest(p).distance, d) << name;
      EXPECT_EQ(static_cast<long>(index.closest(p).facet), facet) << name;
    }
  }
  // Crossing triangles, and those that only touch.
  const Vec3f flat[3] = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 0, 1)};
  const Vec3f through[3] = {Vec3f(0.2f, -0.5f, 0.2f), Vec3f(0.2f, 0.5f, 0.2f), Vec3f(0.3f, 0.5f, 0.3f)};
  const Vec3f onTop[3] = {Vec3f(0.2f, 0, 0.2f), Vec3f(0.2f, 0.5f, 0.2f), Vec3f(0.3f, 0.5f, 0.3f)};
  const Vec3f coplanar[3] = {Vec3f(0.1f, 0, 0.1f), Vec3f(0.5f, 0, 0.1f), Vec3f(0.1f, 0, 0.5f)};
  const Vec3f beside[3] = {Vec3f(2, -0.5f, 0), Vec3f(2, 0.5f, 0), Vec3f(2.1f, 0.5f, 0)};
  EXPECT_TRUE(grasp::trianglesCross(flat, through));
  EXPECT_TRUE(grasp::trianglesCross(through, flat));
  EXPECT_FALSE(grasp::trianglesCross(flat, onTop));
  EXPECT_FALSE(grasp::trianglesCross(flat, coplanar));
  EXPECT_FALSE(grasp::trianglesCross(flat, beside));
  // Bad input: an update of the wrong size, an index past the vertices.
  grasp::SurfaceIndex index(device, {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)}, {0, 1, 2});
  EXPECT_THROW(index.update(std::vector<Vec3f>(2)), std::invalid_argument);
  EXPECT_THROW(grasp::SurfaceIndex(device, {Vec3f(0, 0, 0)}, {0, 1, 2}), std::invalid_argument);
  // An empty surface: nothing near, nothing inside, nothing reaching into it.
  const grasp::SurfaceIndex empty(device, {}, {});
  EXPECT_FALSE(empty.inside(Vec3f(0.0f)));
  EXPECT_EQ(empty.closest(Vec3f(0.0f)).distance, std::numeric_limits<float>::infinity());
  EXPECT_EQ(grasp::surfaceInside(index, empty).facets, 0u);
  EXPECT_TRUE(grasp::verticesInside(empty, std::vector<Vec3f>{Vec3f(0.0f)}).empty());
}

// SurfaceIndex::closest within a distance (check --contacts' nearest facets of every object within
// 10 cm): the same facet and distance as trying every triangle, and nothing beyond the distance.
TEST(Penetration, ClosestWithinADistanceIsTheBruteForceNearestFacet) {
  mesh::Model things;
  things.meshes.push_back(prop("apple.glb").meshes[0]);
  things.meshes.push_back(mesh::makeBox(Vec3f(0.3f, 0.02f, 0.2f)));
  things.meshes.push_back(mesh::makeSphere(0.01f, 12));
  Mat44f at;
  at.setTranslation(Vec3f(0.2f, 1.0f, -0.3f));
  const grasp::Solid solid = grasp::makeSolid(things, at);
  mesh::EmbreeDevice device;
  const grasp::SurfaceIndex index(device, solid.positions, solid.indices);
  std::uint32_t state = 12345;
  auto uniform = [&] {  // a fixed sequence, the same on every run
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / static_cast<float>(1u << 24);
  };
  int within = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3f p = Vec3f(0.2f, 1.0f, -0.3f) + Vec3f(uniform() - 0.5f, uniform() - 0.5f, uniform() - 0.5f) * 0.5f;
    float brute = 0;
    const long expected = grasp::nearestFacet(solid, p, &brute);
    const grasp::SurfaceIndex::Closest got = index.closest(p, 0.1f);
    if (brute <= 0.1f) {
      ++within;
      EXPECT_NEAR(got.distance, brute, 1e-7f) << i;
      // The same facet, or one as near (where two faces meet at an edge or a corner, the float
      // rounding of the two distance formulas picks either).
      const std::uint32_t* t = &solid.indices[3 * got.facet];
      const float toGot = grasp::pointTriangleDistance(p, solid.positions[t[0]], solid.positions[t[1]], solid.positions[t[2]]);
      if (static_cast<long>(got.facet) != expected) {
        EXPECT_NEAR(toGot, brute, 1e-7f) << i;
      }
    } else {
      EXPECT_EQ(got.distance, std::numeric_limits<float>::infinity()) << i;
    }
  }
  EXPECT_GT(within, 600);  // 872 of the 3000 points are within 10 cm
  // Ties go to the lowest facet, as nearestFacet's: the centre of the plane lies on facets 0 and
  // 1's shared edge.
  mesh::Model plane;
  plane.meshes.push_back(mesh::makePlane(1.0f));
  const grasp::Solid flat = grasp::makeSolid(plane, Mat44f());
  EXPECT_EQ(grasp::SurfaceIndex(device, flat.positions, flat.indices).closest(Vec3f(0, 0.1f, 0), 1.0f).facet, 0u);
  EXPECT_EQ(grasp::nearestFacet(flat, Vec3f(0, 0.1f, 0)), 0);
  EXPECT_EQ(grasp::SurfaceIndex(device, {}, {}).closest(Vec3f(0, 0, 0), 1.0f).distance, std::numeric_limits<float>::infinity());
}

}  // namespace
