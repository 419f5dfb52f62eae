# model stage: glTF assets and built-in primitives, flattened to triangle meshes; the procedural
# default hand (built around the rest skeleton); the one Embree device wrapper (embree_device.h),
# here so that grasp and render can both use it.
add_library(hf_model STATIC
  asset_policy.cpp
  embree_device.cpp
  gltf_loader.cpp
  skinned_gltf.cpp
  primitives.cpp
  isosurface_tetra.cpp
  procedural_hand.cpp
  landmarks.cpp
  hand_rig.cpp
  mesh_analysis.cpp)
# tinygltf and TBB (mesh_analysis.cpp's parallel loops) stay private: no public header includes them,
# so later stages never see them.
target_link_libraries(hf_model PUBLIC hf_core hf_skeleton embree PRIVATE TinyGLTF::TinyGLTF TBB::tbb)
hf_target_defaults(hf_model)
