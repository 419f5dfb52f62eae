#include "grasp/object_axis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace hf::grasp {

namespace {

using Matrix3 = std::array<std::array<double, 3>, 3>;

// The eigenvalues (descending) and unit eigenvectors (columns of `vectors`) of a symmetric 3x3
// matrix by cyclic Jacobi rotations: exact to rounding in a few sweeps, and deterministic.
void symmetricEigen(Matrix3 a, std::array<double, 3>& values, Matrix3& vectors) {
  vectors = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    if (!(off > 1e-30)) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (std::abs(a[p][q]) < 1e-300) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {  // a <- a J (columns p, q)
          const double kp = a[k][p], kq = a[k][q];
          a[k][p] = c * kp - s * kq, a[k][q] = s * kp + c * kq;
        }
        for (int k = 0; k < 3; ++k) {  // a <- J^T a (rows p, q)
          const double pk = a[p][k], qk = a[q][k];
          a[p][k] = c * pk - s * qk, a[q][k] = s * pk + c * qk;
        }
        for (int k = 0; k < 3; ++k) {
          const double kp = vectors[k][p], kq = vectors[k][q];
          vectors[k][p] = c * kp - s * kq, vectors[k][q] = s * kp + c * kq;
        }
      }
  }
  std::array<int, 3> order = {0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int i, int j) { return a[i][i] > a[j][j] || (a[i][i] == a[j][j] && i < j); });
  const Matrix3 unsorted = vectors;
  for (int c = 0; c < 3; ++c) {
    values[static_cast<std::size_t>(c)] = a[order[c]][order[c]];
    for (int k = 0; k < 3; ++k) vectors[k][c] = unsorted[k][order[c]];
  }
}

}  // namespace

std::optional<Vec3f> longAxis(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices) {
  // The surface's area, first and second moments: over a triangle (a, b, c) of area A,
  // integral of x dA = A (a + b + c) / 3 and integral of x x^T dA = A / 12 (a a^T + b b^T + c c^T + s s^T),
  // s = a + b + c.
  double area = 0;
  std::array<double, 3> first{};
  Matrix3 second{};
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    if (indices[t] >= positions.size() || indices[t + 1] >= positions.size() || indices[t + 2] >= positions.size()) continue;
    const Vec3f &fa = positions[indices[t]], &fb = positions[indices[t + 1]], &fc = positions[indices[t + 2]];
    const Vec3d a(fa.x, fa.y, fa.z), b(fb.x, fb.y, fb.z), c(fc.x, fc.y, fc.z);
    const double A = 0.5 * ((b - a) % (c - a)).length();
    if (!(A > 0)) continue;
    const Vec3d s = a + b + c;
    area += A;
    for (int i = 0; i < 3; ++i) {
      first[static_cast<std::size_t>(i)] += A * s[i] / 3;
      for (int j = 0; j < 3; ++j) second[i][j] += A / 12 * (a[i] * a[j] + b[i] * b[j] + c[i] * c[j] + s[i] * s[j]);
    }
  }
  if (!(area > 0)) return std::nullopt;
  Matrix3 covariance{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      covariance[i][j] = second[i][j] / area - (first[static_cast<std::size_t>(i)] / area) * (first[static_cast<std::size_t>(j)] / area);
  std::array<double, 3> values{};
  Matrix3 vectors{};
  symmetricEigen(covariance, values, vectors);
  if (!(values[0] >= kLongObjectRatio * values[1])) return std::nullopt;
  Vec3d axis(vectors[0][0], vectors[1][0], vectors[2][0]);
  int largest = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(axis[k]) > std::abs(axis[largest])) largest = k;
  if (axis[largest] < 0) axis = -axis;
  axis.normalize();
  return Vec3f(static_cast<float>(axis.x), static_cast<float>(axis.y), static_cast<float>(axis.z));
}

}  // namespace hf::grasp
