// Vector math shared by every stage.
//
// We use Imath (the math library of OpenEXR, the film industry's standard) rather than our own
// types. Imath's conventions, which every caller must keep in mind:
//   - matrices multiply row vectors: a point transforms as `p * M`, and `A * B` applies A first;
//   - `a ^ b` is the dot product and `a % b` the cross product;
//   - M44f::multVecMatrix transforms a point, multDirMatrix a direction (no translation).
#pragma once

#include <Imath/ImathColor.h>
#include <Imath/ImathMatrix.h>
#include <Imath/ImathMatrixAlgo.h>
#include <Imath/ImathVec.h>

#include <cmath>
#include <numbers>

namespace hf {

using Vec2f = Imath::V2f;
using Vec3f = Imath::V3f;
using Vec3d = Imath::V3d;
using Mat44f = Imath::M44f;
using Mat33f = Imath::M33f;
using Color3f = Imath::C3f;

inline constexpr float kPi = std::numbers::pi_v<float>;

inline float radians(float degrees) { return degrees * (kPi / 180.0f); }
inline float degrees(float radians) { return radians * (180.0f / kPi); }

// Point transform (with translation) and direction transform (without), row-vector convention.
inline Vec3f transformPoint(const Mat44f& m, const Vec3f& p) {
  Vec3f out;
  m.multVecMatrix(p, out);
  return out;
}
inline Vec3f transformDirection(const Mat44f& m, const Vec3f& d) {
  Vec3f out;
  m.multDirMatrix(d, out);
  return out;
}

// The matrix that transforms normals for a point transform m: the inverse transpose of its 3x3 part.
inline Mat44f normalMatrix(const Mat44f& m) {
  Mat44f n = m.inverse().transposed();
  n[3][0] = n[3][1] = n[3][2] = 0.0f;
  n[0][3] = n[1][3] = n[2][3] = 0.0f;
  n[3][3] = 1.0f;
  return n;
}

// Translate, rotate (XYZ Euler angles in degrees, applied X first), then uniform scale first of all:
// the object transform of `OBJECT ... AT ... ROTATE ... SCALE ...`.
inline Mat44f objectTransform(const Vec3f& at, const Vec3f& rotateDegrees, float scale) {
  Mat44f s;
  s.setScale(Vec3f(scale));
  Mat44f r;
  r.setEulerAngles(Vec3f(radians(rotateDegrees.x), radians(rotateDegrees.y), radians(rotateDegrees.z)));
  Mat44f t;
  t.setTranslation(at);
  return s * r * t;
}

}  // namespace hf
