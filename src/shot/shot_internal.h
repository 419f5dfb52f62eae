// The shot stage's helpers shared between its files: shot_scene.cpp reads the MATERIAL commands'
// images and applies them to the objects, shot_hands.cpp applies them to the hands and the
// constructor (shot.cpp) reads them once for both. Not for use outside src/shot.
#pragma once

#include "mesh/mesh.h"
#include "render/scene.h"
#include "script/diagnostics.h"
#include "script/program.h"

#include <memory>
#include <vector>

namespace hf::shot {

// A MATERIAL command's image files, read once however many meshes and hands it restyles.
struct MaterialImages {
  std::shared_ptr<const mesh::TextureImage> baseColor, normal;
  bool ok = true;  // false: a file could not be read (reported at its name)
};

// Reads every MATERIAL command's TEXTURE and NORMALMAP, reporting an unreadable file at the place
// its name was written.
std::vector<MaterialImages> readMaterialImages(const script::Program& program, render::Scene& scene, script::Diagnostics& diagnostics);

// Applies a MATERIAL command's settings (its images read by readMaterialImages) to one material.
void applyMaterial(const script::MaterialDecl& m, const MaterialImages& images, mesh::Material& material);

}  // namespace hf::shot
