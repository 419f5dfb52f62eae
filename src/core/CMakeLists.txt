# Header-only basics every stage shares: vector math (Imath, OpenEXR's own) and the error type.
add_library(hf_core INTERFACE)
target_include_directories(hf_core INTERFACE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(hf_core INTERFACE Imath::Imath)
target_compile_definitions(hf_core INTERFACE HF_VERSION="${PROJECT_VERSION}")

# The TBB implementation of core/parallel_for.h (core/tbb_parallel_for.h), for the callers of the
# jobs; the jobs themselves take a ParallelFor and link no thread library.
add_library(hf_parallel INTERFACE)
target_link_libraries(hf_parallel INTERFACE hf_core TBB::tbb)
