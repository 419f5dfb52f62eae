// Isotropic remeshing of a closed triangle mesh onto an implicit surface (Botsch and Kobbelt, "A
// Remeshing Approach to Multiresolution Modeling", 2004), for meshes whose triangles are badly
// shaped but whose surface is known exactly: the marching-tetrahedra skin of the default hand.
//
// Each iteration, in this order:
//   1. split every edge longer than 4/3 of its target length at its midpoint;
//   2. collapse every edge shorter than 4/5 of its target into its midpoint, unless the collapse
//      breaks the link condition (the two ends share other neighbours than the two opposite
//      vertices: the mesh would stop being a manifold), creates an edge longer than 4/3 of the
//      target, or turns a triangle against the surface's normal;
//   3. flip every edge whose flip brings the four vertices' valences closer to 6 (that is the
//      regular valence of a closed surface's interior), unless the flip folds a triangle or
//      creates an edge that exists already;
//   4. tangential relaxation: every vertex moves toward the centroid of its neighbours in its
//      tangent plane;
//   5. projection: every vertex moves back onto the field's zero set by Newton steps along the
//      gradient (p -= f grad f / |grad f|^2).
// A last pass of Delaunay flips (an edge whose two opposite angles sum to more than 180 degrees)
// and one more relaxation and projection follow. The target edge length is per vertex: uniform, or
// adapted to the surface's curvature (smaller where it bends, for the same chord error), with a
// limited gradation between neighbours so the triangles stay isotropic.
//
// A vertex whose projection would move it far (more than half its target edge) or land where the
// field's normal disagrees with the mesh's (more than 45 degrees) is not projected: the input mesh
// joins the surface's parts there where the surface does not (a web between two fingers closer
// than the input's cells). It keeps the relaxed position and the mesh's own normal; the
// statistics count these vertices.
//
// Topology is kept: the output is closed, 2-manifold and oriented as the input. Output normals
// are the field's normalised gradient (the mesh's area-weighted normal for unprojected vertices).
// Everything is deterministic: the mesh operations run sequentially in a fixed order; the field
// is evaluated in parallel (TBB) per vertex, each vertex on its own, so the result is the same
// for any thread count. The field must be safe to call from several threads at once.
#pragma once

#include "mesh/isosurface_tetra.h"
#include "mesh/mesh.h"

#include <cstddef>
#include <functional>

namespace hf::mesh {

struct RemeshOptions {
  double edgeLength = 0;        // target edge length (model units) where the surface is most curved
                                // (or everywhere when chordError is 0): > 0
  double maxEdgeLength = 0;     // the longest target, where the surface is flat (curvature adaptation
                                // only; 0: edgeLength). >= edgeLength
  double chordError = 0;        // curvature adaptation: the target is sqrt(8 chordError r) for the
                                // surface's smallest radius of curvature r near the vertex, clamped to
                                // edgeLength .. maxEdgeLength; 0 for a uniform target
  double gradation = 0.4;       // a vertex's target is at most its neighbour's plus this times their
                                // distance: the targets change smoothly across the surface
  int iterations = 4;           // of steps 1-5; 0 only projects and flips
  int newtonSteps = 4;          // per projection
  double gradientStep = 1e-5;   // central-difference step for the gradient (model units), > 0
};

struct RemeshStats {
  std::size_t unprojected = 0;  // vertices left off the zero set (see above)
  double maxAbsField = 0;       // the largest |field| over the projected vertices
};

// The remeshed `input`. `input` must be closed and 2-manifold (every directed edge once, its
// reverse once, one fan of triangles around every vertex) with at least 4 vertices; its normals
// are not used. Throws std::invalid_argument for such bad input, options out of range or a
// non-finite position. `stats`, when given, is overwritten.
TriangleMesh remeshIsotropic(const TriangleMesh& input, const ScalarField& field, const RemeshOptions& options,
                             RemeshStats* stats = nullptr);

}  // namespace hf::mesh
