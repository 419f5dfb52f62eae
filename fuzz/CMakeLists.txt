# libFuzzer targets (HF_FUZZ=ON). See docs/fuzzing.md. Configure the whole tree with clang:
#
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DHF_FUZZ=ON -DHF_BUILD_TESTS=OFF \
#       -DHF_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo
#   cmake --build build-fuzz --target script_fuzzer script_fuzz_replay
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

# Clang 14 (Debian 12's) cannot capture a structured binding in a lambda (C++20 P1091/P1381,
# clang 16+), which src/script/resolve.cpp does once (warnAboutKeys: `for (const auto& [key, loc]
# : used)` then `[&] ... t.key == key`). Until that line is changed in src/, the fuzz build compiles
# a copy of resolve.cpp from the build tree with that one loop header rewritten into
# `for (const auto& used_entry : used) { const int& key = ...; const FileLoc& loc = ...;` on the same
# line; `#line` keeps the original file name and line numbers in diagnostics and stack traces.
# The copy is regenerated whenever resolve.cpp changes, and not used once the compiler accepts it.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-std=c++20")
check_cxx_source_compiles("int main() { auto [a, b] = [] { struct P { int x, y; }; return P{1, 2}; }(); return [&] { return a + b; }() - 3; }"
                          HF_FUZZ_CXX_CAPTURES_STRUCTURED_BINDINGS)
unset(CMAKE_REQUIRED_FLAGS)
set(hf_resolve_source ${PROJECT_SOURCE_DIR}/src/script/resolve.cpp)
set_property(DIRECTORY ${PROJECT_SOURCE_DIR} APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${hf_resolve_source})
if(NOT HF_FUZZ_CXX_CAPTURES_STRUCTURED_BINDINGS)
  file(READ ${hf_resolve_source} hf_resolve_text)
  set(hf_binding "for (const auto& [key, loc] : used) {")
  string(FIND "${hf_resolve_text}" "${hf_binding}" hf_binding_at)
  if(hf_binding_at GREATER_EQUAL 0)
    string(REPLACE "${hf_binding}"
           "for (const auto& used_entry : used) { const int& key = used_entry.first; const FileLoc& loc = used_entry.second;"
           hf_resolve_text "${hf_resolve_text}")
    set(hf_resolve_copy ${CMAKE_CURRENT_BINARY_DIR}/clang14-workaround/resolve.cpp)
    file(WRITE ${hf_resolve_copy}.new "#line 1 \"${hf_resolve_source}\"\n${hf_resolve_text}")
    file(COPY_FILE ${hf_resolve_copy}.new ${hf_resolve_copy} ONLY_IF_DIFFERENT)  # no rebuild when unchanged
    get_target_property(hf_script_sources hf_script SOURCES)
    list(TRANSFORM hf_script_sources REPLACE "^(.*/)?resolve\\.cpp$" "${hf_resolve_copy}")
    set_property(TARGET hf_script PROPERTY SOURCES ${hf_script_sources})
    message(STATUS "HF_FUZZ: ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} cannot capture structured bindings; "
                   "hf_script compiles ${hf_resolve_copy} (see fuzz/CMakeLists.txt)")
  endif()
endif()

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

# With tests enabled in the same tree, the regression inputs and the seeds run as CTest tests.
if(HF_BUILD_TESTS)
  add_test(NAME fuzz.script.regressions COMMAND script_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/regressions)
  add_test(NAME fuzz.script.corpus COMMAND script_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
  set_tests_properties(fuzz.script.regressions fuzz.script.corpus PROPERTIES LABELS fuzz)
endif()
