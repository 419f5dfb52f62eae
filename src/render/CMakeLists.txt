# Stage 7: Embree scene, camera, lights, materials, textures, integrator.
add_library(hf_render STATIC scene.cpp texture.cpp integrator.cpp)
# Textures are decoded through OpenImageIO (PNG/JPEG from glTF buffers, EXR environments).
target_link_libraries(hf_render PUBLIC hf_grasp embree TBB::tbb PRIVATE OpenImageIO::OpenImageIO)
hf_target_defaults(hf_render)
# Lets GCC vectorise the shading loops (sqrt without the errno call, compares without
# floating-point-exception semantics); neither changes a computed value. And keeps it from turning
# the small per-packet clearing loops into memset calls (5% of a frame in render_bench).
set_source_files_properties(integrator.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-fno-tree-loop-distribute-patterns")
