# Stage 7: Embree scene, camera, lights, materials, textures, integrator. renderer.h is the stage's
# interface (with scene.h, texture.h, frame.h, render_error.h); camera.h, lights.h, sampling.h,
# surface.h, brdf.h, packet.h, tile_accumulator.h and integrator.h are internal to it.
set(hf_render_shading_sources renderer.cpp camera.cpp lights.cpp surface.cpp integrator.cpp)
add_library(hf_render STATIC scene.cpp texture.cpp cryptomatte.cpp ${hf_render_shading_sources})
# What src/render includes: core, the mesh stage's meshes, materials, asset policy and Embree
# device, and Embree itself (scene.h hands out RTCScene); TBB runs the tiles and OpenImageIO decodes
# textures (PNG/JPEG from glTF buffers, EXR environments), neither seen by a public header.
target_link_libraries(hf_render PUBLIC hf_core hf_mesh embree PRIVATE TBB::tbb OpenImageIO::OpenImageIO)
hf_target_defaults(hf_render)
# Lets GCC vectorise the shading loops (sqrt without the errno call, compares without
# floating-point-exception semantics); neither changes a computed value. And keeps it from turning
# the small per-packet clearing loops into memset calls (5% of a frame in render_bench). On every
# file of the integrator's code, so that a function moved between them computes the same.
set_source_files_properties(${hf_render_shading_sources} PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-fno-tree-loop-distribute-patterns")
