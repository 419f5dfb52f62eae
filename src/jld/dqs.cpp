#include "jld/dqs.h"

#include <algorithm>
#include <cmath>

namespace hf::jld {

DualQuaternion dualQuaternionOf(const Mat44f& m) {
  // Row-vector m: p' = p * R + t, so the column-convention rotation is Q = R^T, Q[i][j] = m[j][i].
  auto q = [&m](int i, int j) { return static_cast<double>(m[j][i]); };
  const double trace = q(0, 0) + q(1, 1) + q(2, 2);
  double w, x, y, z;
  // Shepperd: divide by the largest of the four candidates' roots, never by a small one.
  if (trace > 0) {
    const double s = 2.0 * std::sqrt(1.0 + trace);
    w = 0.25 * s, x = (q(2, 1) - q(1, 2)) / s, y = (q(0, 2) - q(2, 0)) / s, z = (q(1, 0) - q(0, 1)) / s;
  } else if (q(0, 0) >= q(1, 1) && q(0, 0) >= q(2, 2)) {
    const double s = 2.0 * std::sqrt(std::max(1e-300, 1.0 + q(0, 0) - q(1, 1) - q(2, 2)));
    w = (q(2, 1) - q(1, 2)) / s, x = 0.25 * s, y = (q(0, 1) + q(1, 0)) / s, z = (q(0, 2) + q(2, 0)) / s;
  } else if (q(1, 1) >= q(2, 2)) {
    const double s = 2.0 * std::sqrt(std::max(1e-300, 1.0 + q(1, 1) - q(0, 0) - q(2, 2)));
    w = (q(0, 2) - q(2, 0)) / s, x = (q(0, 1) + q(1, 0)) / s, y = 0.25 * s, z = (q(1, 2) + q(2, 1)) / s;
  } else {
    const double s = 2.0 * std::sqrt(std::max(1e-300, 1.0 + q(2, 2) - q(0, 0) - q(1, 1)));
    w = (q(1, 0) - q(0, 1)) / s, x = (q(0, 2) + q(2, 0)) / s, y = (q(1, 2) + q(2, 1)) / s, z = 0.25 * s;
  }
  const double length = std::sqrt(w * w + x * x + y * y + z * z);
  const double sign = w < 0 ? -1.0 : 1.0;  // one representative of q and -q, for reproducible blends
  w *= sign / length, x *= sign / length, y *= sign / length, z *= sign / length;
  const double tx = m[3][0], ty = m[3][1], tz = m[3][2];
  // d = 0.5 (0, t) q = 0.5 (-t.v, w t + t x v).
  DualQuaternion out;
  out.w = static_cast<float>(w), out.x = static_cast<float>(x), out.y = static_cast<float>(y), out.z = static_cast<float>(z);
  out.dw = static_cast<float>(-0.5 * (tx * x + ty * y + tz * z));
  out.dx = static_cast<float>(0.5 * (w * tx + ty * z - tz * y));
  out.dy = static_cast<float>(0.5 * (w * ty + tz * x - tx * z));
  out.dz = static_cast<float>(0.5 * (w * tz + tx * y - ty * x));
  return out;
}

bool isRigidFrame(const Mat44f& m, float tolerance) {
  const Vec3f r0(m[0][0], m[0][1], m[0][2]), r1(m[1][0], m[1][1], m[1][2]), r2(m[2][0], m[2][1], m[2][2]);
  auto near = [tolerance](float value, float target) { return std::abs(value - target) <= tolerance; };  // false for NaN
  return near(r0 ^ r0, 1) && near(r1 ^ r1, 1) && near(r2 ^ r2, 1) && near(r0 ^ r1, 0) && near(r0 ^ r2, 0) && near(r1 ^ r2, 0) &&
         ((r0 % r1) ^ r2) > 0 && near(m[0][3], 0) && near(m[1][3], 0) && near(m[2][3], 0) && near(m[3][3], 1) && std::isfinite(m[3][0]) &&
         std::isfinite(m[3][1]) && std::isfinite(m[3][2]);
}

bool DqsDeformJob::Validate() const {
  if (!skeleton || !binding) return false;
  if (worldFrames.size() != skeleton->size() || jointMotions.size() != skeleton->size()) return false;
  if (binding->vertexCount() != restPositions.size() || binding->weights.size() != restPositions.size()) return false;
  if (positions.size() != restPositions.size() || normals.size() != restNormals.size()) return false;
  if (!restNormals.empty() && restNormals.size() != restPositions.size()) return false;
  for (std::size_t j = 0; j < skeleton->size(); ++j)
    if (!isRigidFrame(worldFrames[j]) || !isRigidFrame(skeleton->joints[j].restFrame)) return false;
  for (const auto& joints : binding->joints)
    for (std::uint16_t j : joints)
      if (j >= skeleton->size()) return false;
  return true;
}

bool DqsDeformJob::Run() const {
  if (!Validate()) return false;
  for (std::size_t j = 0; j < skeleton->size(); ++j) {
    // In double: the motion's rotation is read off its entries, which a float product would round.
    const Imath::M44d motion = Imath::M44d(skeleton->joints[j].restFrame).inverse() * Imath::M44d(worldFrames[j]);
    Mat44f rounded;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) rounded[r][c] = static_cast<float>(motion[r][c]);
    jointMotions[j] = dualQuaternionOf(rounded);
  }
  forChunks(parallelFor, 0, restPositions.size(), 1024, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v != end; ++v) {
      const auto& joints = binding->joints[v];
      const auto& weights = binding->weights[v];
      // The pivot: the first influence with a weight (an unused slot, weight 0, adds nothing).
      const std::size_t first = weights[0] != 0.0f ? 0 : weights[1] != 0.0f ? 1 : weights[2] != 0.0f ? 2 : 3;
      const DualQuaternion& pivot = jointMotions[joints[first]];
      // The blend, each influence in the pivot's hemisphere: branch-free over the four slots.
      float b[8] = {};
      for (std::size_t k = 0; k < kMaxLbsInfluences; ++k) {
        const DualQuaternion& q = jointMotions[joints[k]];
        const float dot = q.w * pivot.w + q.x * pivot.x + q.y * pivot.y + q.z * pivot.z;
        const float weight = dot < 0.0f ? -weights[k] : weights[k];
        b[0] += weight * q.w, b[1] += weight * q.x, b[2] += weight * q.y, b[3] += weight * q.z;
        b[4] += weight * q.dw, b[5] += weight * q.dx, b[6] += weight * q.dy, b[7] += weight * q.dz;
      }
      const float length2 = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3];
      if (!(length2 > 1e-24f)) [[unlikely]] {  // no weights (or no blend): the rest shape
        positions[v] = restPositions[v];
        if (!restNormals.empty()) normals[v] = restNormals[v];
        continue;
      }
      // With the blend (w, v) + eps (dw, d) of squared length n2 = w^2 + v.v, the unit one is it over
      // sqrt(n2); every term below is a product of two of its parts, so one division by n2 does
      // (Kavan et al., algorithm 1: q p q* = p + 2 v x (v x p + w p), the translation
      // 2 (w d - dw v + v x d)), and no square root.
      const float twoOverN2 = 2.0f / length2;
      const float w = b[0];
      const Vec3f axis(b[1], b[2], b[3]), dualAxis(b[5], b[6], b[7]);
      const Vec3f& p = restPositions[v];
      const Vec3f translation = dualAxis * w - axis * b[4] + axis % dualAxis;
      positions[v] = p + (axis % (axis % p + p * w) + translation) * twoOverN2;
      if (restNormals.empty()) continue;
      const Vec3f& n = restNormals[v];
      normals[v] = n + (axis % (axis % n + n * w)) * twoOverN2;
    }
  });
  return true;
}

}  // namespace hf::jld
