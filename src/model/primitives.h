// Built-in objects of the script's `OBJECT name SPHERE r | BOX x y z | PLANE [size]`, and bounds.
//
// All are centred at the origin in model space (metres, Y up) with glTF's conventions: triangles
// wind counter-clockwise seen from outside (front faces), so the geometric normal
// (v1 - v0) x (v2 - v0) - which is also Embree's Ng - points outwards, and the vertex normals agree
// with it. Each mesh uses the default Material and is named after its kind ("sphere", "box",
// "plane").
//
// Bad sizes (zero, negative, NaN or infinite) throw AssetError, the error type callers already
// catch for every object they cannot build; its message names the primitive and the bad value but
// no file, which the caller adds with the script location.
#pragma once

#include "model/mesh.h"

#include <Imath/ImathBox.h>

namespace hf::model {

// A closed UV sphere of the given radius with smooth outward unit normals. `segments` is the
// number of slices around the Y axis (at least 3); there are segments / 2 stacks (at least 2) from
// pole to pole. Each pole is a single vertex with a fan of triangles, so no triangle is degenerate
// and every edge is shared by exactly two triangles: 2 + segments * (stacks - 1) vertices,
// 2 * segments * (stacks - 1) triangles.
TriangleMesh makeSphere(float radius, int segments = 64);

// A closed box with the given full extents along X, Y and Z, flat-shaded: 4 vertices per face
// (24 in all, so each face has its own normal) and 12 triangles. Faces share corner positions but
// not vertices, so edges are shared by two triangles by position, not by index.
TriangleMesh makeBox(Vec3f size);

// A size x size square in the XZ plane at y = 0, normal +Y: 4 vertices, 2 triangles,
// counter-clockwise seen from above (+Y). One-sided geometry: the renderer decides about backs.
TriangleMesh makePlane(float size);

// The axis-aligned box around every position of the mesh (used or not by an index); an empty
// box (Imath's isEmpty()) when there are no positions.
Imath::Box3f bounds(const TriangleMesh& mesh);

// The union of the bounds of all the model's meshes; empty when the model has no positions.
Imath::Box3f bounds(const Model& model);

}  // namespace hf::model
