# libFuzzer targets (HF_FUZZ=ON). See docs/fuzzing.md. Configure the whole tree with clang:
#
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DHF_FUZZ=ON -DHF_BUILD_TESTS=OFF \
#       -DHF_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo
#   cmake --build build-fuzz --target script_fuzzer script_fuzz_replay
#   cmake --build build-fuzz --target gltf_fuzzer gltf_fuzz_replay
#
# The libraries under test must be compiled with coverage instrumentation and the sanitizers too,
# not only the fuzz target: add_compile_options() here would not reach src/, so this file sets the
# options on those targets directly (target_compile_options works on targets of any directory).
# Their INTERFACE link options make every executable that links them (handfactory, the other
# stages' programs) link the sanitizer runtimes, so a full build of this tree still links.

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HF_FUZZ needs clang with libFuzzer: configure with CC=clang CXX=clang++ (got ${CMAKE_CXX_COMPILER_ID})")
endif()

set(HF_FUZZ_SANITIZERS "address,undefined" CACHE STRING "Sanitizers for the fuzz build (with libFuzzer's coverage)")
set(hf_fuzz_compile_options
    -fsanitize=fuzzer-no-link,${HF_FUZZ_SANITIZERS}
    -fno-sanitize-recover=undefined  # UBSan findings abort, so libFuzzer records them as crashes
    -fno-omit-frame-pointer -g)

# The stages the script fuzzer runs. hf_core is header-only (INTERFACE): its code is compiled,
# and instrumented, in these libraries and in the fuzz target.
set(hf_fuzzed_libraries hf_script hf_anim)
foreach(lib IN LISTS hf_fuzzed_libraries)
  target_compile_options(${lib} PRIVATE ${hf_fuzz_compile_options})
  target_link_options(${lib} INTERFACE -fsanitize=${HF_FUZZ_SANITIZERS})
endforeach()

# script_fuzzer: the libFuzzer program.
add_executable(script_fuzzer script_fuzzer.cpp)
hf_target_defaults(script_fuzzer)
target_compile_options(script_fuzzer PRIVATE ${hf_fuzz_compile_options})
target_link_options(script_fuzzer PRIVATE -fsanitize=fuzzer,${HF_FUZZ_SANITIZERS})
target_link_libraries(script_fuzzer PRIVATE hf_script hf_anim)

# script_fuzz_replay FILE|DIR...: the same checks on given inputs, without libFuzzer's main (for
# fuzz/regressions/ and for debugging a single input under gdb).
add_executable(script_fuzz_replay script_fuzzer.cpp)
hf_target_defaults(script_fuzz_replay)
target_compile_definitions(script_fuzz_replay PRIVATE HF_FUZZ_REPLAY_MAIN)
target_compile_options(script_fuzz_replay PRIVATE -fsanitize=${HF_FUZZ_SANITIZERS} -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
target_link_options(script_fuzz_replay PRIVATE -fsanitize=${HF_FUZZ_SANITIZERS})
target_link_libraries(script_fuzz_replay PRIVATE hf_script hf_anim)

# gltf_fuzzer and gltf_fuzz_replay: glTF/GLB loading (hf_mesh's objects, hf_hand's skinned hands), the same way. tinygltf itself is
# Debian's shared library, not instrumented: coverage is our loaders' and the asset policy's.
foreach(stage hf_mesh hf_hand)
  target_compile_options(${stage} PRIVATE ${hf_fuzz_compile_options})
  target_link_options(${stage} INTERFACE -fsanitize=${HF_FUZZ_SANITIZERS})
endforeach()
add_executable(gltf_fuzzer gltf_fuzzer.cpp)
hf_target_defaults(gltf_fuzzer)
target_compile_options(gltf_fuzzer PRIVATE ${hf_fuzz_compile_options})
target_link_options(gltf_fuzzer PRIVATE -fsanitize=fuzzer,${HF_FUZZ_SANITIZERS})
target_link_libraries(gltf_fuzzer PRIVATE hf_mesh hf_hand)
add_executable(gltf_fuzz_replay gltf_fuzzer.cpp)
hf_target_defaults(gltf_fuzz_replay)
target_compile_definitions(gltf_fuzz_replay PRIVATE HF_FUZZ_REPLAY_MAIN)
target_compile_options(gltf_fuzz_replay PRIVATE -fsanitize=${HF_FUZZ_SANITIZERS} -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
target_link_options(gltf_fuzz_replay PRIVATE -fsanitize=${HF_FUZZ_SANITIZERS})
target_link_libraries(gltf_fuzz_replay PRIVATE hf_mesh hf_hand)

# With tests enabled in the same tree, the regression inputs and the seeds run as CTest tests. The
# libFuzzer program runs them (-runs=0: execute the inputs, no fuzzing) because it enforces a time
# and memory budget per input, so a resource-exhaustion regression fails instead of taking the machine.
# The budget is 30 s of wall time: the two 500,000-command expansions in regressions/ take about
# 6 s of CPU under the sanitizers, and the machine may be shared; the bugs they guard against took
# minutes.
if(HF_BUILD_TESTS)
  foreach(set regressions corpus)
    add_test(NAME fuzz.script.${set}
             COMMAND script_fuzzer -runs=0 -timeout=30 -rss_limit_mb=2048 ${CMAKE_CURRENT_SOURCE_DIR}/${set})
    set_tests_properties(fuzz.script.${set} PROPERTIES LABELS fuzz TIMEOUT 600)
    add_test(NAME fuzz.gltf.${set}
             COMMAND gltf_fuzzer -runs=0 -timeout=10 -rss_limit_mb=2048 ${CMAKE_CURRENT_SOURCE_DIR}/gltf_${set})
    set_tests_properties(fuzz.gltf.${set} PROPERTIES LABELS fuzz TIMEOUT 600)
  endforeach()
endif()
