# Google Benchmark programs. Timings live here, never in tests.

# render_bench: hf::render::renderFrameInto against a bare Embree loop doing the same ray work on the
# same RTCScene (the "speed limit"), per packet width and TBB thread count. See docs/benchmarks.md.
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE hf_render hf_mesh embree TBB::tbb benchmark::benchmark)
hf_target_defaults(render_bench)

# script_bench: parsing and resolving long scripts (goal: 100,000 lines well under a second).
add_executable(script_bench script_bench.cpp)
target_link_libraries(script_bench PRIVATE hf_script benchmark::benchmark_main)
hf_target_defaults(script_bench)

# deform_bench: the per-frame deformation of the default hand's skin, JLD against linear blend and dual-quaternion
# skinning with four influences, at 1 and 2 TBB threads, with a JLD / LBS / DQS ratio summary.
add_executable(deform_bench deform_bench.cpp)
target_link_libraries(deform_bench PRIVATE hf_jld hf_grasp hf_hand hf_mesh hf_skeleton hf_parallel TBB::tbb benchmark::benchmark)
hf_target_defaults(deform_bench)

# grasp_bench: REACH plus GRASP solve time per grasp, as a ratio against one JLD deform of the same
# hand in the same run (docs/benchmarks.md).
add_executable(grasp_bench grasp_bench.cpp)
target_link_libraries(grasp_bench PRIVATE hf_shot benchmark::benchmark)
hf_target_defaults(grasp_bench)

# embree_hang_repro: standalone reproduction of the Embree 3.13.5 rtcOccluded16 hang (COHERENT
# context after a coherent rtcIntersect16, instanced scene). Not built by default.
add_executable(embree_hang_repro EXCLUDE_FROM_ALL embree_hang_repro.cpp)
target_link_libraries(embree_hang_repro PRIVATE embree)
hf_target_defaults(embree_hang_repro)

# jld_measure: the shape measurements of docs/jld.md (volume, crease intersections, knuckle
# thickness; JLD, LBS, DQS and rigid covering). Not a timing; prints a Markdown table.
add_executable(jld_measure jld_measure.cpp)
target_link_libraries(jld_measure PRIVATE hf_jld hf_hand hf_mesh hf_skeleton hf_script)
target_compile_definitions(jld_measure PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hf_target_defaults(jld_measure)

# frame_bench: one production frame of scripts/grasp_apple.hf at 1920x1080 (script's samples, the
# default AOVs, EXR + PNG) split into timeline + FK, deformation, BVH update, tracing + shading and file
# writing, at 1 and 2 threads, with the phase shares, the 2/1-thread speed-up and the peak RSS.
add_executable(frame_bench frame_bench.cpp)
target_link_libraries(frame_bench PRIVATE hf_app TBB::tbb benchmark::benchmark)
target_compile_definitions(frame_bench PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hf_target_defaults(frame_bench)

# penetration_bench: the penetration part of `check --contacts` on a scripts/grasp_apple.hf frame,
# measured both ways with Embree (grasp/penetration.h) against the old brute-force winding-number
# path, at 1 and 2 threads, with a two-way / brute-force ratio summary.
add_executable(penetration_bench penetration_bench.cpp)
target_link_libraries(penetration_bench PRIVATE hf_app TBB::tbb benchmark::benchmark)
target_compile_definitions(penetration_bench PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hf_target_defaults(penetration_bench)

# cryptomatte_bench: a scripts/grasp_apple.hf frame at 1920x1080 on 2 threads rendered and written
# as an EXR with the default AOVs and with Cryptomatte added, with the crypto / without ratios.
add_executable(cryptomatte_bench cryptomatte_bench.cpp)
target_link_libraries(cryptomatte_bench PRIVATE hf_shot TBB::tbb benchmark::benchmark)
target_compile_definitions(cryptomatte_bench PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hf_target_defaults(cryptomatte_bench)

# camera_bench: the cost of depth of field and motion blur (2 and 3 time steps) against a pinhole
# without a shutter on the same frame of scripts/blur_throw.hf, as ratios measured in one run.
add_executable(camera_bench camera_bench.cpp)
target_link_libraries(camera_bench PRIVATE hf_shot hf_render hf_script hf_mesh TBB::tbb benchmark::benchmark)
target_compile_definitions(camera_bench PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hf_target_defaults(camera_bench)
