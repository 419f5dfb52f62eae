// The default hand's mesh quality (issue 21): well-shaped triangles at every DETAIL, vertices on
// the field's zero set, normals the field's gradient, and the same exact normals on the JLD path's
// shading normals at rest (they were recomputed from the triangles, off by up to 24 degrees).
#include "temp_dir.h"
#include "hand/procedural_hand.h"
#include "mesh/mesh_analysis.h"
#include "shot/shot.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace {

using hf::Vec3d;
using hf::Vec3f;
using hf::hand::HandModel;
using hf::script::Side;

constexpr double kDegrees = 180.0 / 3.14159265358979323846;

const hf::skeleton::Skeleton& defaultSkeleton() {
  static const hf::skeleton::Skeleton skeleton = hf::skeleton::buildDefaultSkeleton(hf::script::Program{});
  return skeleton;
}

HandModel buildHand(float detailMillimetres, Side side = Side::Right) {
  hf::hand::HandModelOptions options;
  options.cellSize = detailMillimetres * 0.001f;
  return hf::hand::buildDefaultHand(defaultSkeleton(), side, options);
}

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

// The smallest angle of triangle t, in degrees (0 for a degenerate one).
double minAngleDegrees(const hf::mesh::TriangleMesh& mesh, std::size_t t) {
  const Vec3d p[3] = {toDouble(mesh.positions[mesh.indices[3 * t]]), toDouble(mesh.positions[mesh.indices[3 * t + 1]]),
                      toDouble(mesh.positions[mesh.indices[3 * t + 2]])};
  double smallest = 180.0;
  for (int c = 0; c < 3; ++c) {
    const Vec3d u = p[(c + 1) % 3] - p[c], v = p[(c + 2) % 3] - p[c];
    const double lu = u.length(), lv = v.length();
    if (!(lu > 0 && lv > 0)) return 0.0;
    smallest = std::min(smallest, std::acos(std::clamp((u ^ v) / (lu * lv), -1.0, 1.0)) * kDegrees);
  }
  return smallest;
}

// The share of triangles whose smallest angle is at least `degrees`.
double shareAtLeast(const hf::mesh::TriangleMesh& mesh, double degrees) {
  std::size_t good = 0;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) good += minAngleDegrees(mesh, t) >= degrees ? 1 : 0;
  return static_cast<double>(good) / static_cast<double>(mesh.triangleCount());
}

// The exact surface normal at p: the field's normalised gradient (central differences, 2 um).
Vec3d fieldNormal(const hf::mesh::ScalarField& field, const Vec3d& p) {
  const double h = 2e-6;
  return Vec3d(field(p + Vec3d(h, 0, 0)) - field(p - Vec3d(h, 0, 0)), field(p + Vec3d(0, h, 0)) - field(p - Vec3d(0, h, 0)),
               field(p + Vec3d(0, 0, h)) - field(p - Vec3d(0, 0, h)))
      .normalized();
}

double angleDegrees(const Vec3d& a, const Vec3d& b) {
  return std::acos(std::clamp((a ^ b) / (a.length() * b.length()), -1.0, 1.0)) * kDegrees;
}

double percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<std::size_t>(q * static_cast<double>(values.size())))];
}

// Per vertex, the angle between `normals` and the field's normal at the rest vertex.
std::vector<double> normalErrors(const HandModel& model, std::span<const Vec3f> normals, const hf::mesh::ScalarField& field) {
  std::vector<double> errors(normals.size());
  for (std::size_t v = 0; v < normals.size(); ++v)
    errors[v] = angleDegrees(toDouble(normals[v]), fieldNormal(field, toDouble(model.skin.positions[v])));
  return errors;
}

// Every directed edge once, its reverse once: closed, manifold (at edges), consistently oriented.
bool closedAndOriented(const hf::mesh::TriangleMesh& mesh) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t)
    for (int c = 0; c < 3; ++c) ++directed[{mesh.indices[3 * t + c], mesh.indices[3 * t + (c + 1) % 3]}];
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) return false;
  }
  return true;
}

struct Quality {
  double share20 = 0, maxField = 0, onSurface = 0, p99NormalError = 0;
};

Quality measure(float detailMillimetres) {
  const auto start = std::chrono::steady_clock::now();
  const HandModel model = buildHand(detailMillimetres);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const hf::mesh::ScalarField field = hf::hand::defaultHandField(defaultSkeleton(), Side::Right);
  Quality q;
  q.share20 = shareAtLeast(model.skin, 20.0);
  std::size_t on = 0;
  for (const Vec3f& p : model.skin.positions) {
    const double f = std::abs(field(toDouble(p)));
    q.maxField = std::max(q.maxField, f);
    on += f < 2e-5 ? 1 : 0;  // 20 um: float positions of a metre-sized model, and Newton's tolerance
  }
  q.onSurface = static_cast<double>(on) / static_cast<double>(model.skin.positions.size());
  q.p99NormalError = percentile(normalErrors(model, model.skin.normals, field), 0.99);
  std::printf("DETAIL %.1f (built in %.2f s): %zu vertices, %zu triangles, %.3f %% with min angle >= 20, %.3f %% on the surface, max |field| %.2e m, p99 normal %.3f deg\n",
              static_cast<double>(detailMillimetres), seconds, model.skin.positions.size(), model.skin.triangleCount(), 100.0 * q.share20,
              100.0 * q.onSurface, q.maxField, q.p99NormalError);
  return q;
}

// `onSurfaceShare`: of the vertices within 20 um of the zero set. `normalLimit`: the p99 of the angle between the skin's normals and the field's. A vertex the
// remesher could not project (where the cells join two fingers that the surface keeps apart: the
// webs, more of them the coarser the cells) keeps the mesh's normal.
void expectWellShaped(float detailMillimetres, double normalLimit, double onSurfaceShare = 0.99) {
  const Quality q = measure(detailMillimetres);
  EXPECT_GE(q.share20, 0.99);
  EXPECT_GE(q.onSurface, onSurfaceShare);
  EXPECT_LT(q.p99NormalError, normalLimit);
}

// The JLD path's shading normals at rest against the exact surface normal.
std::vector<double> jldRestNormalErrors(float detailMillimetres) {
  hf::test::TempDir dir;
  char script[160];
  std::snprintf(script, sizeof script, "DEFORM JLD\nHAND RIGHT DEFAULT DETAIL %g\nFINGER1 RIGHT INDEX FLEXION 1 1 1 0\n",
                static_cast<double>(detailMillimetres));
  const std::unique_ptr<hf::shot::LoadedShot> loaded = hf::shot::loadShot(dir.write("rest.hf", script).string());
  EXPECT_FALSE(loaded->diagnostics.hasErrors());
  if (!loaded->shot) return {};
  loaded->shot->prepareFrame(1);
  const std::vector<hf::shot::Shot::HandView> hands = loaded->shot->hands();
  EXPECT_EQ(hands.size(), 1u);
  if (hands.size() != 1) return {};
  const hf::shot::Shot::HandView& view = hands[0];
  EXPECT_EQ(view.normals.size(), view.positions.size());
  // At rest the deformed skin is the rest skin (the actor's default transform is the identity).
  float moved = 0;
  for (std::size_t v = 0; v < view.positions.size(); ++v) moved = std::max(moved, (view.positions[v] - view.model->skin.positions[v]).length());
  EXPECT_LT(moved, 1e-5f);
  return normalErrors(*view.model, view.normals, hf::hand::defaultHandField(defaultSkeleton(), Side::Right));
}

void expectJldRestNormalsExact(float detailMillimetres) {
  const std::vector<double> errors = jldRestNormalErrors(detailMillimetres);
  ASSERT_FALSE(errors.empty());
  const double median = percentile(errors, 0.5), p95 = percentile(errors, 0.95), p99 = percentile(errors, 0.99);
  std::printf("DETAIL %.1f JLD rest shading normals vs field: median %.3f, p95 %.3f, p99 %.3f deg\n", static_cast<double>(detailMillimetres),
              median, p95, p99);
  EXPECT_LT(p99, 2.0);
}

}  // namespace

TEST(HandMeshQuality, WellShapedAtDetail3) { expectWellShaped(3.0f, 0.5); }
TEST(HandMeshQuality, WellShapedAtDetail6) { expectWellShaped(6.0f, 1.0); }
TEST(HandMeshQuality, WellShapedAtDetail10) { expectWellShaped(10.0f, 1.5); }
// Not at 20 mm: the cells are wider than every gap between the fingers (a mitten), and the edges
// stay at most 6 mm where the skin bends (the landmarks need vertices at a fingertip's sides), so
// the remesher fills the merged webs with vertices it cannot project (docs/hand_model.md).
// Slow under the sanitizers (labelled `slow` in tests/CMakeLists.txt).
TEST(HandMeshQualitySlow, WellShapedAtDetail1_5) { expectWellShaped(1.5f, 0.5); }
TEST(HandMeshQualitySlow, WellShapedAtDetail1) { expectWellShaped(1.0f, 0.5); }

// Closed, manifold, oriented outward, free of self-intersections at rest, and LEFT the mirror.
TEST(HandMeshQuality, ClosedManifoldAndFreeOfSelfIntersections) {
  for (float mm : {3.0f, 6.0f}) {
    SCOPED_TRACE(mm);
    const HandModel right = buildHand(mm);
    EXPECT_TRUE(closedAndOriented(right.skin));
    EXPECT_GT(hf::mesh::signedVolume(right.skin), 0.0025);
    EXPECT_EQ(hf::mesh::selfIntersectingPairs(right.skin.positions, right.skin.indices, 4.0 * mm * 0.001), 0u);
    const HandModel left = buildHand(mm, Side::Left);
    ASSERT_EQ(left.skin.positions.size(), right.skin.positions.size());
    ASSERT_EQ(left.skin.indices.size(), right.skin.indices.size());
    for (std::size_t v = 0; v < right.skin.positions.size(); ++v)
      ASSERT_EQ(left.skin.positions[v], Vec3f(-right.skin.positions[v].x, right.skin.positions[v].y, right.skin.positions[v].z));
  }
}

TEST(HandMeshQuality, JldRestNormalsAreTheFieldNormalsAtDetail3And6) {
  expectJldRestNormalsExact(3.0f);
  expectJldRestNormalsExact(6.0f);
}
TEST(HandMeshQualitySlow, JldRestNormalsAreTheFieldNormalsAtDetail1_5) { expectJldRestNormalsExact(1.5f); }
