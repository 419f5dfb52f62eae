cmake_minimum_required(VERSION 3.25)
project(handfactory VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HF_BUILD_TESTS "Build the GoogleTest suite and golden tests" ON)
option(HF_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HF_FUZZ "Build the libFuzzer targets (needs clang: CC=clang CXX=clang++)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(HandfactoryDependencies)
include(HandfactoryWarnings)

# The pipeline, one library per stage; each links only the stages before it.
add_subdirectory(src/core)
add_subdirectory(src/script)
add_subdirectory(src/anim)
add_subdirectory(src/skeleton)
add_subdirectory(src/mesh)
add_subdirectory(src/hand)
add_subdirectory(src/jld)
add_subdirectory(src/grasp)
add_subdirectory(src/render)
add_subdirectory(src/image)
add_subdirectory(src/shot)
add_subdirectory(src/export)
add_subdirectory(src/app)

if(HF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HF_FUZZ)
  add_subdirectory(fuzz)
endif()

# make_props: writes the committed props of scenes/props/ and the environment of scenes/env/
# (tools/make_props.cpp); OpenImageIO encodes their PNG textures and the EXR.
add_executable(make_props tools/make_props.cpp)
target_link_libraries(make_props PRIVATE TinyGLTF::TinyGLTF OpenImageIO::OpenImageIO)
hf_target_defaults(make_props)
# make_clip: writes the committed animation clip scenes/clips/right_wave.glb (tools/make_clip.cpp,
# through tools/clip_glb.h: the paper's angles made into the WebXR hand's node rotations).
add_executable(make_clip tools/make_clip.cpp)
target_link_libraries(make_clip PRIVATE hf_hand hf_skeleton TinyGLTF::TinyGLTF)
hf_target_defaults(make_clip)

# `cmake --install build --prefix /opt/handfactory`: the program, and the farm's job script where
# `handfactory farm submit` looks for it (<prefix>/share/handfactory/farm/slurm/render.sbatch).
include(GNUInstallDirs)
install(TARGETS handfactory RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS farm/slurm/render.sbatch DESTINATION ${CMAKE_INSTALL_DATADIR}/handfactory/farm/slurm)
