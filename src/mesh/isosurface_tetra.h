// Marching tetrahedra on a rectilinear grid: a closed, manifold, consistently oriented triangle mesh
// of the zero set of a scalar field (negative inside).
//
// Each grid cell is split into the six Kuhn (Freudenthal) tetrahedra around its main diagonal, the
// same split in every cell, so the tetrahedra of neighbouring cells share faces exactly. The
// zero set of the piecewise linear interpolant on that tetrahedral mesh is a 2-manifold without
// boundary whenever no grid value is 0 (they are nudged to a tiny positive value) and the
// outermost grid points are outside (they are forced to be). Vertices lie on grid edges (shared
// between tetrahedra through an edge id, so the mesh is watertight), each refined onto the true
// zero of the field along its edge but kept strictly inside the edge (2 % of its length from
// either end); every triangle therefore stays inside its tetrahedron and the mesh cannot
// intersect itself. Triangles are oriented counter-clockwise seen from outside (positive values),
// vertex normals are the normalised field gradient (central differences).
//
// The field is evaluated in a narrow band only: the grid is visited in blocks of points; a block
// whose centre value exceeds lipschitz * (block half diagonal + one cell diagonal) in magnitude
// cannot hold the surface and gets that centre value everywhere.
//
// Everything is sequential and in a fixed order, so the same grid and field give the same vertices
// and triangles in the same order.
#pragma once

#include "mesh/mesh.h"

#include <functional>
#include <vector>

namespace hf::mesh {

// Strictly increasing coordinates along each axis, at least two per axis.
struct IsoGrid {
  std::vector<double> x, y, z;
};

using ScalarField = std::function<double(const Vec3d&)>;

struct IsoOptions {
  double lipschitz = 1.5;      // a bound on |grad field| (for the narrow-band test)
  double normalStep = 1e-4;    // central-difference step for the normals (field units)
  int blockSize = 4;           // grid points per block edge for the narrow-band test
  int refineIterations = 5;    // Illinois iterations for each edge vertex
};

TriangleMesh polygonizeTetrahedra(const IsoGrid& grid, const ScalarField& field, const IsoOptions& options = {});

}  // namespace hf::mesh
