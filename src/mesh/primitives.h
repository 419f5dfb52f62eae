// Built-in objects of the script's `OBJECT name SPHERE r | BOX x y z | CYLINDER r h | PLANE [size]`,
// and bounds.
//
// All are centred at the origin in model space (metres, Y up) with glTF's conventions: triangles
// wind counter-clockwise seen from outside (front faces), so the geometric normal
// (v1 - v0) x (v2 - v0) - which is also Embree's Ng - points outwards, and the vertex normals agree
// with it. Each mesh uses the default Material and is named after its kind ("sphere", "box",
// "cylinder", "plane").
//
// Bad sizes (zero, negative, NaN or infinite) throw AssetError, the error type callers already
// catch for every object they cannot build; its message names the primitive and the bad value but
// no file, which the caller adds with the script location.
#pragma once

#include "mesh/mesh.h"

#include <Imath/ImathBox.h>

namespace hf::mesh {

// The triangles' order is the facet numbering of the script's AUTO_* commands (and of `handfactory
// facets`), in model space, before the OBJECT's AT, ROTATE and SCALE; docs/grasping.md has it too.

// A closed UV sphere of the given radius with smooth outward unit normals. `segments` is the
// number of slices around the Y axis (at least 3); there are segments / 2 stacks (at least 2) from
// pole to pole. Each pole is a single vertex with a fan of triangles, so no triangle is degenerate
// and every edge is shared by exactly two triangles: 2 + segments * (stacks - 1) vertices,
// 2 * segments * (stacks - 1) triangles.
// Facets, with n = segments, m = stacks, slice s (0 .. n-1) spanning the longitudes phi from
// 360 s / n to 360 (s + 1) / n degrees, measured about +Y from +Z towards +X, and band r (1 .. m-2)
// the colatitudes theta from 180 r / m to 180 (r + 1) / m degrees from +Y:
//   s                        the north cap's fan (around +Y), slice s;
//   n + 2 (n (r - 1) + s)    and the next: band r, slice s (two triangles of the quad);
//   n + 2 n (m - 2) + s      the south cap's fan (around -Y), slice s.
// The script's SPHERE (64 segments, 32 stacks): 3968 facets, 0-63 the north cap, 64 + 128 (r - 1)
// + 2 s the bands (1888 and 1889 face +X just above the equator, 1856 and 1857 +Z), 3904-3967 the
// south cap.
TriangleMesh makeSphere(float radius, int segments = 64);

// A closed box with the given full extents along X, Y and Z, flat-shaded: 4 vertices per face
// (24 in all, so each face has its own normal) and 12 triangles. Faces share corner positions but
// not vertices, so edges are shared by two triangles by position, not by index.
// Facets, two per face: 0, 1 the +X face; 2, 3 -X; 4, 5 +Y (the top); 6, 7 -Y (the bottom); 8, 9
// +Z; 10, 11 -Z. Each face's two triangles split it along the diagonal from its (-u, -v) to its
// (+u, +v) corner, the first on the (+u, -v) side, with (u, v) = (Y, Z) for +X, (Z, Y) for -X,
// (Z, X) for +Y, (X, Z) for -Y, (X, Y) for +Z, (Y, X) for -Z: the top's facet 4 is the half towards
// -X and +Z, corners (-x, -z), (-x, +z), (+x, +z) (x, z the half sizes); facet 5 the half towards
// +X and -Z.
TriangleMesh makeBox(Vec3f size);

// A closed cylinder of the given radius and height, its axis along Y from y = -height / 2 to
// +height / 2, with flat caps. A mesh, not an implicit surface, so the renderer, the contact solvers,
// the penetration queries and `handfactory facets` all see the same facets; its normals are exact:
// the side's vertex normals are the true radial unit normals (interpolated across a facet and
// normalised, they are the radial normal of the point's own longitude, however the cylinder is
// sized), the caps' the axis (flat-shaded, with their own vertices, so the rims are sharp). With
// 64 segments the side's facets lie within r (1 - cos(pi / 64)) = 0.0012 r of the true surface
// (0.05 mm at r = 4 cm). `segments` (3 to 8192) is the number of slices around Y; slice s spans
// the longitudes phi from 360 s / n to 360 (s + 1) / n degrees, measured about +Y from +Z towards
// +X, as the sphere's. 4 n + 2 vertices, 4 n triangles.
// Facets, with n = segments (the script's CYLINDER: 64, so 256 facets):
//   2 s, 2 s + 1    the side, slice s (the quad's two triangles: 2 s has the bottom edge, 2 s + 1
//                   the top edge); slice 0 (facets 0, 1) starts at +Z, slice n / 4 (of 64:
//                   slice 16, facets 32, 33) at +X, slice n / 2 (64, 65) at -Z;
//   2 n + s         the top cap (+Y), slice s: a fan around the cap's centre;
//   3 n + s         the bottom cap (-Y), slice s.
TriangleMesh makeCylinder(float radius, float height, int segments = 64);

// A size x size square in the XZ plane at y = 0, normal +Y: 4 vertices, 2 triangles,
// counter-clockwise seen from above (+Y). One-sided geometry: the renderer decides about backs.
// Facets: 0 the half x <= z (corners (-h, -h), (-h, +h), (+h, +h) in x, z), 1 the half x >= z;
// both face +Y.
TriangleMesh makePlane(float size);

// The axis-aligned box around every position of the mesh (used or not by an index); an empty
// box (Imath's isEmpty()) when there are no positions.
Imath::Box3f bounds(const TriangleMesh& mesh);

// The union of the bounds of all the model's meshes; empty when the model has no positions.
Imath::Box3f bounds(const Model& model);

}  // namespace hf::mesh
