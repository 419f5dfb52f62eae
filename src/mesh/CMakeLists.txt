# mesh stage: triangle meshes and what needs nothing but them: built-in primitives, glTF objects
# loaded under the asset policy, mesh analysis (normals, volumes, self-intersections) and quality
# (triangle shape, shading normals against the surface, a region's self-intersections), the
# isosurface mesher and its isotropic remesher, and the one Embree device wrapper
# (embree_device.h), here so that the hand,
# grasp and render stages can all use it.
add_library(hf_mesh STATIC
  asset_policy.cpp
  embree_device.cpp
  gltf_loader.cpp
  primitives.cpp
  isosurface_tetra.cpp
  remesh.cpp
  mesh_analysis.cpp
  mesh_quality.cpp)
# tinygltf and TBB (mesh_analysis.cpp's parallel loops) stay private: no public header includes
# them. gltf_document.h (the glTF reading shared with the hand stage's skinned loader) does include
# tinygltf, so the stages that include it link TinyGLTF themselves.
target_link_libraries(hf_mesh PUBLIC hf_core embree PRIVATE TinyGLTF::TinyGLTF TBB::tbb)
hf_target_defaults(hf_mesh)
# The per-frame normal jobs' loops (mesh_analysis.cpp) vectorise their square roots only without
# errno semantics (no value changes: the same flags as jld.cpp and the renderer's shading). The
# normal transfer's loop also has an AVX2 version that must give the baseline's bits: no
# contraction into fused multiply-adds, whatever the target.
set_source_files_properties(mesh_analysis.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
