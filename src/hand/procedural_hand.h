// The procedural DEFAULT hand and arm (`HAND RIGHT DEFAULT`): skin and fingernails built around the
// default skeleton's rest pose, in the actor's rest space (metres; see skeleton/skeleton.h).
//
// The skin is an implicit surface: a signed distance field of swept spheres along the rest
// skeleton (rounded cones whose radius varies linearly along each segment: upper arm, forearm,
// the four finger metacarpals, the thumb's metacarpal and three phalanges per finger) with
// anatomical shaping (elliptic, dorso-ventrally flattened finger sections, finger pads, dorsal
// knuckle bumps, a rounded palm slab, thenar and hypothenar eminences), joined by polynomial
// smooth minima, polygonised by marching tetrahedra (mesh/isosurface_tetra.h) and remeshed into
// isotropic triangles on the field's zero set (mesh/remesh.h). It is ONE
// closed, manifold, outward-facing triangle mesh with smooth unit normals, free of
// self-intersections by construction. The nails are five separate small closed shells (a curved
// slab that follows the dorsal skin of each distal phalanx, 0.15 mm above it) in one mesh with
// its own material. docs/hand_model.md describes the model, its numbers and the landmarks.
//
// Determinism: the same skeleton and options give the same meshes, vertex and triangle order.
// LEFT is the exact mirror image of RIGHT (x -> -x, triangle winding flipped): the same vertex
// numbering, so the landmarks (placed on the RIGHT mesh, hand/landmarks.h) have the same numbers
// on both sides. Both sides are built from the
// skeleton's RIGHT rest positions (the skeleton's LEFT side is their mirror image).
#pragma once

#include "hand/landmarks.h"
#include "mesh/isosurface_tetra.h"
#include "mesh/mesh.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hf::hand {

struct HandModelOptions {
  float cellSize = 0.003f;      // metres: the level of detail (grid spacing of the hand), 0.0005 .. 0.02.
                                // The script's `HAND side DEFAULT DETAIL mm` sets it to mm * 0.001f;
                                // 3 mm (the default): about 32k skin triangles; 1.5 mm: 65k
                                // (extreme close-ups); landmark vertex numbers depend on it. The
                                // limits allow float rounding: 20 * 0.001f is a little over 0.02f
  float armCellScale = 2.0f;    // along the straight parts of the upper arm and forearm the grid
                                // is this much coarser along the arm's axis (1 .. 16); across it
                                // stays cellSize. 2 (it was 8): the remesher refines the cells'
                                // slivers, and 8 x 1 cells folded under its relaxation

};

struct HandModel {
  mesh::TriangleMesh skin;    // upper arm, forearm, palm and five fingers: one closed manifold mesh
  mesh::TriangleMesh nails;   // five closed nail shells (thumb to pinky), their own material
  // Named skin vertices, landmarkNames() order (hand/landmarks.h): placeLandmarks on the skin,
  // for the default hand and a glTF hand alike (app/shot.cpp places a glTF hand's).
  std::vector<Landmark> landmarks;
};

// The default hand of `side` in the skeleton's rest pose. Throws std::invalid_argument for options
// out of range and for a skeleton without the right arm's joints.
HandModel buildDefaultHand(const skeleton::Skeleton& skeleton, script::Side side, const HandModelOptions& options = {});

// The skin's field in the same rest space as buildDefaultHand's skin of `side` (LEFT mirrored):
// negative inside, zero on the true surface, close to a signed distance (|gradient| about 1) near
// it. Its normalised gradient is the hand's exact surface normal, which the skin's normals are
// (tests compare shading normals with it). Pure and thread-safe; the returned function owns its
// data. Throws std::invalid_argument as buildDefaultHand does for a skeleton without the arm.
mesh::ScalarField defaultHandField(const skeleton::Skeleton& skeleton, script::Side side);

// The model's landmark of that name, or -1 (case-sensitive): hand/landmarks.h's findLandmark.
long findLandmark(const HandModel& model, std::string_view name);

}  // namespace hf::hand
