// What the grasp-stage tests share (attachment_test, contact_solver_test, intersection_test,
// penetration_test): a script resolved with its default skeleton, the props of scenes/props, and
// matrix rows and differences.
#pragma once

#include "core/math.h"
#include "mesh/gltf_loader.h"
#include "script_test_support.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

namespace hf::grasp::testing {

// Row i of m (row vectors: row 3 is the translation).
inline Vec3f row(const Mat44f& m, int i) { return Vec3f(m[i][0], m[i][1], m[i][2]); }

inline float maxDifference(const Mat44f& a, const Mat44f& b) {
  float worst = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) worst = std::max(worst, std::abs(a[i][j] - b[i][j]));
  return worst;
}

// A script resolved from text (no errors expected) and the default skeleton it builds.
struct Shot {
  std::unique_ptr<script::testing::Parsed> parsed;
  skeleton::Skeleton skeleton;
  explicit Shot(const std::string& text) : parsed(script::testing::parse(text)), skeleton(skeleton::buildDefaultSkeleton(parsed->program)) {
    EXPECT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  }
};

// ---- the props of scenes/props (tools/make_props.cpp; numbering in scenes/props/README.md) -----

inline mesh::Model prop(const std::string& name) { return mesh::loadGltf(std::filesystem::path(HF_SOURCE_DIR) / "scenes/props" / name); }

}  // namespace hf::grasp::testing
