# Google Benchmark programs. Timings live here, never in tests.

# render_bench: hf::render::renderFrameInto against a bare Embree loop doing the same ray work on the
# same RTCScene (the "speed limit"), per packet width and TBB thread count. See docs/benchmarks.md.
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE hf_render embree TBB::tbb benchmark::benchmark)
hf_target_defaults(render_bench)
