# model stage: glTF assets and built-in primitives, flattened to triangle meshes; the procedural
# default hand (built around the rest skeleton).
add_library(hf_model STATIC
  gltf_loader.cpp
  primitives.cpp
  isosurface_tetra.cpp
  procedural_hand.cpp)
# tinygltf stays private: no public header includes it, so later stages never see it.
target_link_libraries(hf_model PUBLIC hf_core hf_skeleton PRIVATE TinyGLTF::TinyGLTF)
hf_target_defaults(hf_model)
