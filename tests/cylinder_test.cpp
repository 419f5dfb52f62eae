// The CYLINDER primitive (issue 23 item 5): the mesh (closed, outward, its facets numbered as
// primitives.h says, exact normals), the script's OBJECT ... CYLINDER and its located errors, the
// rendered surface (ray hits on the side and the caps, their normals, a non-uniformly sized unit
// prototype), and the grasp stage's queries on it (inside, distance, facets, an AUTO_* contact).
#include "grasp/contact.h"
#include "grasp/intersection.h"
#include "mesh/primitives.h"
#include "mesh_test_support.h"
#include "render/renderer.h"
#include "script_test_support.h"
#include "shot/frame_setup.h"
#include "shot/shot.h"
#include "temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <tuple>

using namespace hf;
using mesh::testing::expectNear;
using mesh::testing::triangleNormal;
using script::testing::expectError;
using script::testing::parse;

namespace {

// A position rounded to a micrometre grid, to match corners shared by different vertices.
std::tuple<long, long, long> grid(const Vec3f& p) {
  return {std::lround(p.x * 1e6), std::lround(p.y * 1e6), std::lround(p.z * 1e6)};
}

}  // namespace

TEST(CylinderMesh, IsClosedOutwardWithTheDocumentedCounts) {
  const mesh::TriangleMesh c = mesh::makeCylinder(0.04f, 0.1f);
  mesh::testing::expectWellFormed(c);
  EXPECT_EQ(c.name, "cylinder");
  EXPECT_EQ(c.positions.size(), 4u * 64u + 2u);
  EXPECT_EQ(c.triangleCount(), 256u);
  // Closed: every edge, by position, is shared by exactly two triangles, once each way.
  std::map<std::pair<std::tuple<long, long, long>, std::tuple<long, long, long>>, int> edges;
  for (std::size_t t = 0; t < c.triangleCount(); ++t)
    for (int e = 0; e < 3; ++e) {
      const Vec3f a = c.positions[c.indices[3 * t + e]], b = c.positions[c.indices[3 * t + (e + 1) % 3]];
      ++edges[{grid(a), grid(b)}];
    }
  for (const auto& [edge, count] : edges) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(edges.count({edge.second, edge.first}), 1u) << "an open edge";
  }
  // Outward: each triangle's winding agrees with its vertices' normals and points away from the axis
  // (the side) or along it (the caps).
  for (std::size_t t = 0; t < c.triangleCount(); ++t) {
    const Vec3f n = triangleNormal(c, t).normalized();
    const Vec3f centre = (c.positions[c.indices[3 * t]] + c.positions[c.indices[3 * t + 1]] + c.positions[c.indices[3 * t + 2]]) / 3.0f;
    EXPECT_GT(n ^ c.normals[c.indices[3 * t]], 0.99f) << "facet " << t;
    if (t < 128) {
      EXPECT_GT(n ^ Vec3f(centre.x, 0, centre.z).normalized(), 0.999f) << "facet " << t;
    }
  }
  // Every position on the surface: the side's on the radius, the caps' within it, y at +-h/2.
  for (const Vec3f& p : c.positions) {
    const float radial = std::hypot(p.x, p.z);
    EXPECT_LE(radial, 0.04f + 1e-7f);
    EXPECT_TRUE(std::abs(std::abs(p.y) - 0.05f) < 1e-7f) << p;
    if (radial > 1e-6f) {
      EXPECT_NEAR(radial, 0.04f, 1e-7f);
    }
  }
}

TEST(CylinderMesh, FacetsAreNumberedAsDocumented) {
  const mesh::TriangleMesh c = mesh::makeCylinder(1.0f, 2.0f);
  auto facetNormal = [&](std::size_t t) { return triangleNormal(c, t).normalized(); };
  // Slice 0 starts at +Z, slice 16 at +X, slice 32 at -Z (each spans 5.625 degrees onwards).
  const float mid = 5.625f / 2 * kPi / 180;  // the slice's middle
  expectNear(facetNormal(0), Vec3f(std::sin(mid), 0, std::cos(mid)), 1e-5f);
  expectNear(facetNormal(1), Vec3f(std::sin(mid), 0, std::cos(mid)), 1e-5f);
  expectNear(facetNormal(32), Vec3f(std::cos(mid), 0, -std::sin(mid)), 1e-5f);
  expectNear(facetNormal(64), Vec3f(-std::sin(mid), 0, -std::cos(mid)), 1e-5f);
  // 2s has the bottom edge, 2s + 1 the top edge.
  auto lowest = [&](std::size_t t) {
    return std::min({c.positions[c.indices[3 * t]].y, c.positions[c.indices[3 * t + 1]].y, c.positions[c.indices[3 * t + 2]].y});
  };
  auto highest = [&](std::size_t t) {
    return std::max({c.positions[c.indices[3 * t]].y, c.positions[c.indices[3 * t + 1]].y, c.positions[c.indices[3 * t + 2]].y});
  };
  auto count = [&](std::size_t t, float y) {
    int n = 0;
    for (int k = 0; k < 3; ++k) n += c.positions[c.indices[3 * t + k]].y == y;
    return n;
  };
  for (std::size_t s = 0; s < 64; ++s) {
    EXPECT_EQ(count(2 * s, -1.0f), 2) << "facet " << 2 * s;
    EXPECT_EQ(count(2 * s + 1, 1.0f), 2) << "facet " << 2 * s + 1;
    EXPECT_EQ(lowest(2 * s), -1.0f);
    EXPECT_EQ(highest(2 * s + 1), 1.0f);
  }
  for (std::size_t t = 128; t < 192; ++t) expectNear(facetNormal(t), Vec3f(0, 1, 0), 1e-6f);
  for (std::size_t t = 192; t < 256; ++t) expectNear(facetNormal(t), Vec3f(0, -1, 0), 1e-6f);
  // The top cap's slice s lies between longitudes s and s + 1, as the side's.
  const Vec3f top = (c.positions[c.indices[3 * 144]] + c.positions[c.indices[3 * 144 + 1]] + c.positions[c.indices[3 * 144 + 2]]) / 3.0f;
  EXPECT_GT(top.x, 0.5f * std::abs(top.z));  // slice 16, just past +X
}

TEST(CylinderMesh, SideNormalsAreTheExactRadialNormals) {
  const mesh::TriangleMesh c = mesh::makeCylinder(0.02f, 0.12f, 64);
  for (std::size_t v = 0; v < c.positions.size(); ++v) {
    const Vec3f& p = c.positions[v];
    const Vec3f& n = c.normals[v];
    const bool cap = std::abs(n.y) > 0.5f;
    if (cap) expectNear(n, Vec3f(0, p.y > 0 ? 1.0f : -1.0f, 0), 0);
    else expectNear(n, Vec3f(p.x, 0, p.z) / 0.02f, 1e-6f);
  }
}

TEST(CylinderMesh, BadSizesAreRejected) {
  EXPECT_THROW(mesh::makeCylinder(0.0f, 1.0f), mesh::AssetError);
  EXPECT_THROW(mesh::makeCylinder(1.0f, -1.0f), mesh::AssetError);
  EXPECT_THROW(mesh::makeCylinder(NAN, 1.0f), mesh::AssetError);
  EXPECT_THROW(mesh::makeCylinder(1.0f, INFINITY), mesh::AssetError);
  EXPECT_THROW(mesh::makeCylinder(1.0f, 1.0f, 2), mesh::AssetError);
  try {
    mesh::makeCylinder(1.0f, -2.0f);
  } catch (const mesh::AssetError& e) {
    EXPECT_NE(std::string(e.what()).find("CYLINDER height"), std::string::npos) << e.what();
  }
}

// ---- the script ---------------------------------------------------------------------------------

TEST(CylinderScript, ReadsRadiusHeightAndTheObjectOptions) {
  auto parsed = parse("OBJECT GLASS CYLINDER 0.035 0.11 AT -0.2 1.0 0.4 ROTATE 90 0 0 SCALE 2 COLOR 0.2 0.5 0.9\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  ASSERT_EQ(parsed->program.objects.size(), 1u);
  const script::ObjectDecl& o = parsed->program.objects[0];
  EXPECT_EQ(o.shape, script::ObjectShape::Cylinder);
  EXPECT_FLOAT_EQ(o.radius, 0.035f);
  EXPECT_FLOAT_EQ(o.height, 0.11f);
  expectNear(o.at, Vec3f(-0.2f, 1.0f, 0.4f));
  expectNear(o.rotate, Vec3f(90, 0, 0));
  EXPECT_FLOAT_EQ(o.scale, 2.0f);
  ASSERT_TRUE(o.color);
  EXPECT_FLOAT_EQ(o.color->z, 0.9f);
}

TEST(CylinderScript, BadArgumentsAreLocatedErrors) {
  expectError("OBJECT C CYLINDER 0.04\n", 1, 23, "missing cylinder height");
  expectError("OBJECT C CYLINDER\n", 1, 18, "missing cylinder radius");
  expectError("OBJECT C CYLINDER -1 0.1\n", 1, 19, "cylinder radius must be in");
  expectError("OBJECT C CYLINDER 0.04 0\n", 1, 24, "cylinder height must be in");
  expectError("OBJECT C CYLINDER 0.04 tall\n", 1, 24, "cylinder height must be a number");
  expectError("OBJECT C CYLINDR 0.04 0.1\n", 1, 10, "did you mean 'CYLINDER'");
  expectError("OBJECT C CYLINDER 0.04 0.1 HEIGHT 2\n", 1, 28, "expected object option");
}

// ---- rendered: a mesh prototype sized by its instance -----------------------------------------

namespace {

struct RenderedCylinder {
  test::TempDir dir;
  std::unique_ptr<shot::LoadedShot> loaded;
  render::Frame frame;
  // A 4 cm x 10 cm cylinder at (0, 1, 0), seen from `eye`.
  RenderedCylinder(const std::string& eye, const std::string& up) {
    loaded = shot::loadShot(dir.write("c.hf", "OBJECT C CYLINDER 0.04 0.1 AT 0 1 0\nCAMERA EYE " + eye +
                                                  "\nCAMERA LOOKAT 0 1 0\nCAMERA UP " + up + "\nCAMERA FOV 30\n"
                                                  "RESOLUTION 48 48\nSAMPLES 1\n").string());
    EXPECT_FALSE(loaded->diagnostics.hasErrors()) << loaded->diagnostics.format(loaded->sources);
    if (!loaded->shot) return;
    loaded->shot->prepareFrame(1);
    render::RenderSettings settings = shot::renderSettings(loaded->program, {});
    settings.aovs = render::kAovPosition | render::kAovNormal;
    frame = render::renderFrame(loaded->shot->scene(), loaded->shot->cameraAt(1), loaded->shot->lighting(), settings);
  }
  int channel(const std::string& name) const {
    for (std::size_t c = 0; c < frame.channelNames.size(); ++c)
      if (frame.channelNames[c] == name) return static_cast<int>(c);
    return -1;
  }
  Vec3f at(int x, int y, const std::string& prefix) const {
    const auto c = static_cast<std::size_t>(channel(prefix + ".x"));
    return Vec3f(frame.at(x, y, c), frame.at(x, y, c + 1), frame.at(x, y, c + 2));
  }
};

}  // namespace

TEST(CylinderRender, RaysHitTheSideWithItsRadialNormal) {
  RenderedCylinder r("0 1.02 0.5", "0 1 0");  // in front, a little above the middle: the side only
  ASSERT_TRUE(r.loaded->shot);
  ASSERT_GE(r.channel("P.x"), 0);
  int hits = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      if (r.frame.at(x, y, 3) < 1) continue;  // not wholly covered
      const Vec3f p = r.at(x, y, "P"), n = r.at(x, y, "N");
      if (std::abs(p.y - 1.0f) > 0.049f) continue;  // a rim
      ++hits;
      // On the side: within the facets' sagitta (0.048 mm) of the radius, facing out radially.
      EXPECT_NEAR(std::hypot(p.x, p.z), 0.04f, 6e-5f) << x << "," << y;
      expectNear(n, Vec3f(p.x, 0, p.z).normalized(), 2e-3f);
    }
  EXPECT_GT(hits, 50);
}

TEST(CylinderRender, RaysFromAboveHitTheCapFacingUp) {
  RenderedCylinder r("0 1.6 0.001", "0 0 -1");  // straight above
  ASSERT_TRUE(r.loaded->shot);
  int hits = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      if (r.frame.at(x, y, 3) < 1) continue;
      const Vec3f p = r.at(x, y, "P"), n = r.at(x, y, "N");
      ++hits;
      EXPECT_NEAR(p.y, 1.05f, 1e-5f);  // the top cap, 5 cm above the centre: the size is the instance's (0.04, 0.1, 0.04)
      EXPECT_LE(std::hypot(p.x, p.z), 0.04f + 1e-5f);
      expectNear(n, Vec3f(0, 1, 0), 1e-5f);
    }
  EXPECT_GT(hits, 20);
}

// ---- the grasp stage's queries ----------------------------------------------------------------

TEST(CylinderGrasp, InsideDistanceAndFacetsLikeTheOtherShapes) {
  mesh::Model model;
  model.meshes.push_back(mesh::makeCylinder(0.04f, 0.1f));
  Mat44f at;
  at.setTranslation(Vec3f(0.1f, 1.0f, 0.2f));
  const grasp::Solid solid = grasp::makeSolid(model, at);
  EXPECT_EQ(grasp::facetCount(model), 256u);
  EXPECT_NEAR(grasp::windingNumber(solid, Vec3f(0.1f, 1.0f, 0.2f)), 1.0, 1e-6);
  EXPECT_NEAR(grasp::windingNumber(solid, Vec3f(0.13f, 1.04f, 0.2f)), 1.0, 1e-6);
  EXPECT_NEAR(grasp::windingNumber(solid, Vec3f(0.1f, 1.06f, 0.2f)), 0.0, 1e-6);   // over the top
  EXPECT_NEAR(grasp::windingNumber(solid, Vec3f(0.145f, 1.0f, 0.2f)), 0.0, 1e-6);  // beside it
  // 1 cm in front of facet 0/1 (+Z), 5 mm over the top cap, 5 mm inside the side.
  EXPECT_NEAR(grasp::distanceToSurface(solid, Vec3f(0.1f, 1.0f, 0.25f)), 0.01f, 5e-5f);
  EXPECT_NEAR(grasp::distanceToSurface(solid, Vec3f(0.1f, 1.055f, 0.2f)), 0.005f, 1e-6f);
  EXPECT_NEAR(grasp::distanceToSurface(solid, Vec3f(0.135f, 1.0f, 0.2f)), 0.005f, 5e-5f);
  EXPECT_EQ(grasp::nearestFacet(solid, Vec3f(0.1f, 1.0f + 0.03f, 0.2f + 0.05f)) / 2, 0);  // slice 0, the side
  const long top = grasp::nearestFacet(solid, Vec3f(0.1f, 1.07f, 0.2f));
  EXPECT_GE(top, 128);
  EXPECT_LT(top, 192);
  const std::optional<grasp::FacetFrame> bottom = grasp::facetFrame(model, 200, at);
  ASSERT_TRUE(bottom);
  expectNear(bottom->y, Vec3f(0, -1, 0), 1e-6f);
  EXPECT_NEAR(bottom->origin.y, 0.95f, 1e-6f);
}
