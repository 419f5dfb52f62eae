cmake_minimum_required(VERSION 3.25)
# One golden test: render a script small, compare every frame with its reference in golden/.
#
#   cmake -DHF=<handfactory> -DSCRIPT=<x.hf> -DGOLDEN_DIR=<golden/> -DOUT_DIR=<build dir> -P golden_test.cmake
#
# With the environment variable HF_UPDATE_GOLDEN=1 the rendered frames replace the references
# instead (see docs/testing.md): do that only when a change of the image is intended.
get_filename_component(name "${SCRIPT}" NAME_WE)
set(out "${OUT_DIR}/${name}")
file(REMOVE_RECURSE "${out}")
file(MAKE_DIRECTORY "${out}")

# The golden settings: 320x240, 4 samples, four frames spread over the shot (first, last and two in-betweens, so interpolation is covered too).
execute_process(
  COMMAND "${HF}" render "${SCRIPT}" -o "${out}/${name}.####.png" --resolution 320x240 --spp 4 --frame-sample 4 --quiet
  RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "golden ${name}: render failed (exit ${status})")
endif()
file(GLOB rendered RELATIVE "${out}" "${out}/${name}.*.png")
list(SORT rendered)
if(NOT rendered)
  message(FATAL_ERROR "golden ${name}: the render wrote no frame")
endif()

if("$ENV{HF_UPDATE_GOLDEN}" STREQUAL "1")
  file(GLOB old "${GOLDEN_DIR}/${name}.*.png")
  if(old)
    file(REMOVE ${old})
  endif()
  foreach(frame IN LISTS rendered)
    file(COPY "${out}/${frame}" DESTINATION "${GOLDEN_DIR}")
  endforeach()
  message(STATUS "golden ${name}: references regenerated: ${rendered}")
  return()
endif()

# Thresholds: a pixel fails when a channel differs by more than 0.01 (2.5/255); the test fails
# when more than 0.1% of the pixels fail.
set(failures "")
foreach(frame IN LISTS rendered)
  set(reference "${GOLDEN_DIR}/${frame}")
  if(NOT EXISTS "${reference}")
    list(APPEND failures "${frame}: no reference ${reference} (new script or frame range? regenerate with HF_UPDATE_GOLDEN=1)")
    continue()
  endif()
  string(REPLACE ".png" ".diff.png" diff "${out}/${frame}")
  execute_process(
    COMMAND "${HF}" diff "${reference}" "${out}/${frame}" --fail 0.01 --failpercent 0.1 --diff "${diff}"
    RESULT_VARIABLE status OUTPUT_VARIABLE report ERROR_VARIABLE report)
  if(NOT status EQUAL 0 AND NOT status EQUAL 1)
    list(APPEND failures "${frame}: differs from ${reference}\n    new image:  ${out}/${frame}\n    diff image: ${diff}\n${report}")
  endif()
endforeach()
file(GLOB references RELATIVE "${GOLDEN_DIR}" "${GOLDEN_DIR}/${name}.*.png")
foreach(reference IN LISTS references)
  if(NOT reference IN_LIST rendered)
    list(APPEND failures "${reference}: a reference with no rendered frame (frame range changed? regenerate with HF_UPDATE_GOLDEN=1)")
  endif()
endforeach()
if(failures)
  string(JOIN "\n" text ${failures})
  message(FATAL_ERROR "golden ${name}:\n${text}")
endif()
message(STATUS "golden ${name}: ${rendered} match")
