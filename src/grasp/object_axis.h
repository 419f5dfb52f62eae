// The axis an object is long along (GRASP POWER's wrap: the fingers run round it, the thumb across).
#pragma once

#include "core/math.h"

#include <cstdint>
#include <optional>
#include <span>

namespace hf::grasp {

// An object is long when its surface's largest second moment about its centre is at least this
// many times the next: a cylinder of radius r and height h with its caps has a ratio of about
// (h^2/12 + ...) / (r^2/2 + ...): 2.6 for r = 4 cm, h = 12 cm; a sphere, a cube or an apple about 1.
inline constexpr double kLongObjectRatio = 1.5;

// The unit principal axis of the surface's second moment (area-weighted over the triangles, so the
// tessellation does not weigh: a ring of cap vertices counts by its area, not its count), when the
// object is long by kLongObjectRatio; nullopt for a round or cubic object, or an empty or degenerate
// (zero area) surface. The sign is fixed (its largest component positive) so that the same object
// gives the same axis on every run. `indices`: three per triangle into `positions`.
std::optional<Vec3f> longAxis(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices);

}  // namespace hf::grasp
