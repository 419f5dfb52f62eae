include(GoogleTest)

# hf_add_gtest(name source... LIBS lib... [LABELS label...] [CLI]): one GoogleTest program, its
# tests registered with CTest (with those labels). HF_SOURCE_DIR is the source tree (scripts/,
# scenes/). CLI: the tests also run the real handfactory executable (HF_CLI_PATH,
# tests/cli_test_support.h), which is built first.
function(hf_add_gtest name)
  cmake_parse_arguments(ARG "CLI" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  hf_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(ARG_CLI)
    target_compile_definitions(${name} PRIVATE HF_CLI_PATH="$<TARGET_FILE:handfactory>")
    add_dependencies(${name} handfactory)
  endif()
  if(ARG_LABELS)
    gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# Stages land one by one; a test program joins the build once its source exists.
foreach(stage script anim render)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}_test.cpp)
    hf_add_gtest(${stage}_test ${stage}_test.cpp LIBS hf_${stage})
  endif()
endforeach()
# The render tests build meshes with the mesh stage's primitives and set TBB's thread count;
# render_shading_test also writes PNG textures through OpenImageIO (TBB and OpenImageIO are private
# to hf_render). Shared helpers: tests/render_test_support.h.
target_link_libraries(render_test PRIVATE hf_mesh TBB::tbb)
hf_add_gtest(render_shading_test render_shading_test.cpp LIBS hf_render hf_mesh TBB::tbb OpenImageIO::OpenImageIO)
# The film camera (focal length, thin lens) and motion blur in the renderer.
hf_add_gtest(camera_lens_test camera_lens_test.cpp LIBS hf_render hf_mesh TBB::tbb)
# The shadow terminator on smooth-shaded coarse meshes (the lift of shadow rays, docs/rendering.md).
hf_add_gtest(shadow_terminator_test shadow_terminator_test.cpp LIBS hf_render hf_mesh)
# The image stage. exr_test decodes the EXRs with OpenEXR itself and image_io_test looks at
# OpenEXR's thread pool (tests/image_test_support.h).
hf_add_gtest(exr_test exr_test.cpp LIBS hf_image OpenEXR::OpenEXR)
hf_add_gtest(image_io_test image_io_test.cpp LIBS hf_image OpenEXR::OpenEXR)
hf_add_gtest(image_compare_test image_compare_test.cpp LIBS hf_image)
# The compositing contract: the shot's frames and metadata as written, read back with OpenEXR itself
# and composited with oiiotool.
hf_add_gtest(compositing_test compositing_test.cpp LIBS hf_shot hf_image hf_render hf_script OpenEXR::OpenEXR)
hf_add_gtest(script_commands_test script_commands_test.cpp LIBS hf_script)
hf_add_gtest(script_language_test script_language_test.cpp LIBS hf_script)
hf_add_gtest(script_input_test script_input_test.cpp LIBS hf_script)
# The skeleton stage (tests/skeleton_test_support.h).
hf_add_gtest(skeleton_test skeleton_test.cpp LIBS hf_skeleton)
hf_add_gtest(forward_kinematics_test forward_kinematics_test.cpp LIBS hf_skeleton)
hf_add_gtest(forward_kinematics_pivot_test forward_kinematics_pivot_test.cpp LIBS hf_skeleton)
hf_add_gtest(rigid_covering_test rigid_covering_test.cpp LIBS hf_jld)
hf_add_gtest(jld_deform_test jld_deform_test.cpp LIBS hf_jld hf_parallel TBB::tbb)
# JLD's per-frame job (its plan, batch loops on 4 and 8 lanes) against its single-vertex path, bit for bit.
hf_add_gtest(jld_frame_test jld_frame_test.cpp LIBS hf_jld hf_hand hf_script hf_skeleton hf_anim hf_parallel TBB::tbb)
# Dual-quaternion skinning: the job on a tube and on the default hand, DEFORM DQS through the shot
# (posed and rendered, the WebXR hand) and the script.
hf_add_gtest(dqs_test dqs_test.cpp LIBS hf_jld hf_shot hf_render hf_hand hf_mesh hf_script hf_skeleton hf_anim hf_parallel TBB::tbb)
hf_add_gtest(jld_rounding_test jld_rounding_test.cpp LIBS hf_jld hf_mesh hf_hand hf_skeleton hf_script)
hf_add_gtest(jld_inbetween_test jld_inbetween_test.cpp LIBS hf_jld)
hf_add_gtest(finger_contact_test finger_contact_test.cpp LIBS hf_jld hf_mesh hf_hand hf_skeleton hf_script hf_parallel TBB::tbb)
# The contacts' search structures (jld/nearest_vertex.h) against the plain scans, bit for bit.
hf_add_gtest(contact_search_test contact_search_test.cpp LIBS hf_jld hf_hand hf_skeleton hf_script hf_anim)
# The palm contact: the fist's fingertips against the palm (issue 21), through the jobs and the shot.
hf_add_gtest(palm_contact_test palm_contact_test.cpp LIBS hf_jld hf_shot hf_mesh hf_hand hf_skeleton hf_script hf_anim hf_parallel TBB::tbb)
hf_add_gtest(finger_volume_test finger_volume_test.cpp LIBS hf_jld hf_shot hf_mesh hf_hand hf_skeleton hf_script hf_anim hf_parallel TBB::tbb)
# The closed fist at DETAIL 6 against LBS per joint region (issue 21; the three regions not fixed held at their counts).
hf_add_gtest(fist_detail6_test fist_detail6_test.cpp LIBS hf_shot)
# The thumb web at a spread thumb (jld_formulas.h: the thumb web arc and its first dorsal interosseous).
hf_add_gtest(jld_thumb_web_test jld_thumb_web_test.cpp LIBS hf_jld hf_parallel TBB::tbb)
hf_add_gtest(jld_crease_test jld_crease_test.cpp LIBS hf_jld hf_parallel TBB::tbb)
hf_add_gtest(hand_rig_test hand_rig_test.cpp LIBS hf_jld TinyGLTF::TinyGLTF)
# The mesh stage: the glTF object loader (valid files, materials and textures, broken files) and
# the primitives (tests/mesh_test_support.h, tests/gltf_test_support.h).
hf_add_gtest(gltf_loader_test gltf_loader_test.cpp LIBS hf_mesh)
hf_add_gtest(gltf_materials_test gltf_materials_test.cpp LIBS hf_mesh)
hf_add_gtest(gltf_broken_files_test gltf_broken_files_test.cpp LIBS hf_mesh)
hf_add_gtest(primitives_test primitives_test.cpp LIBS hf_mesh)
hf_add_gtest(hand_mesh_test hand_mesh_test.cpp LIBS hf_hand embree)
# The default hand's mesh quality (issue 21). The DETAIL 1.5 cases (HandMeshQualitySlow.*) are
# labelled `slow`: a few seconds in Release, much longer under the sanitizers (`-LE slow` skips them).
add_executable(hand_mesh_quality_test hand_mesh_quality_test.cpp)
hf_target_defaults(hand_mesh_quality_test)
target_link_libraries(hand_mesh_quality_test PRIVATE hf_shot hf_hand hf_mesh hf_skeleton hf_script GTest::gtest_main)
gtest_discover_tests(hand_mesh_quality_test TEST_FILTER "-HandMeshQualitySlow.*" DISCOVERY_TIMEOUT 60)
gtest_discover_tests(hand_mesh_quality_test TEST_FILTER "HandMeshQualitySlow.*" DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow)
hf_add_gtest(remesh_test remesh_test.cpp LIBS hf_mesh TBB::tbb)
hf_add_gtest(mesh_analysis_test mesh_analysis_test.cpp LIBS hf_mesh TBB::tbb)
# The per-frame normal jobs, bit for bit the plain loops whatever their blocking and thread count.
hf_add_gtest(normal_jobs_test normal_jobs_test.cpp LIBS hf_mesh TBB::tbb)
# check --mesh's measurements (mesh/mesh_quality.h, and jld::regionVolume on meshes with known volumes).
hf_add_gtest(mesh_quality_test mesh_quality_test.cpp LIBS hf_mesh hf_jld)
hf_add_gtest(skinned_gltf_test skinned_gltf_test.cpp LIBS hf_hand)
# The grasp stage: objects held, the contact solvers, intersection, penetration; each links the
# stages it includes (tests/grasp_test_support.h includes script/, skeleton/ and mesh/).
hf_add_gtest(attachment_test attachment_test.cpp LIBS hf_grasp hf_anim hf_mesh hf_script hf_skeleton)
hf_add_gtest(contact_solver_test contact_solver_test.cpp LIBS hf_grasp hf_anim hf_hand hf_jld hf_mesh hf_script hf_skeleton)
hf_add_gtest(contact_patch_test contact_patch_test.cpp LIBS hf_grasp hf_anim hf_hand hf_jld hf_mesh hf_script hf_skeleton)
hf_add_gtest(intersection_test intersection_test.cpp LIBS hf_grasp hf_mesh hf_script hf_skeleton)
hf_add_gtest(penetration_test penetration_test.cpp LIBS hf_grasp hf_hand hf_mesh hf_script hf_skeleton TBB::tbb)
# The shot stage; the test also reads the script, skeleton and attachment headers it includes.
hf_add_gtest(shot_test shot_test.cpp LIBS hf_shot hf_grasp hf_script hf_skeleton)
# Issue 23: the CYLINDER primitive (mesh, script, rendered, grasp queries) and REACH (the arm's
# inverse kinematics, checked by forward kinematics through the shot).
hf_add_gtest(cylinder_test cylinder_test.cpp LIBS hf_shot hf_render hf_grasp hf_mesh hf_script)
# Issue 23: the contact-aware skin (pads flattened on held objects, their volume kept; CONTACT_SKIN).
hf_add_gtest(contact_skin_test contact_skin_test.cpp LIBS hf_shot hf_grasp hf_jld hf_mesh hf_script TBB::tbb)
hf_add_gtest(reach_test reach_test.cpp LIBS hf_app hf_shot hf_grasp hf_hand hf_script hf_skeleton hf_anim CLI)
# Issue 23 item 3: the force-closure quality (the epsilon metric, against an independent support-function
# minimum) and check --contacts' per-grasp contacts and quality, text and JSON (in-process and the CLI).
hf_add_gtest(grasp_quality_test grasp_quality_test.cpp LIBS hf_grasp hf_mesh)
hf_add_gtest(contacts_report_test contacts_report_test.cpp LIBS hf_app hf_grasp hf_mesh hf_script hf_skeleton nlohmann_json::nlohmann_json TBB::tbb CLI)
# Issue 23: GRASP (the autograsp), measured on the shot's rendered skin; the command's errors.
# Its acceptance matrix (36 grasps, each loaded with the contact-aware skin on and off: minutes in
# Release) is labelled `once`: the sanitizer run skips it (tools/setup.sh), the other GRASP tests
# run there too.
add_executable(autograsp_test autograsp_test.cpp)
hf_target_defaults(autograsp_test)
target_link_libraries(autograsp_test PRIVATE hf_app hf_shot hf_grasp hf_jld hf_hand hf_mesh hf_script hf_skeleton GTest::gtest_main)
target_compile_definitions(autograsp_test PRIVATE HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(autograsp_test WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TEST_FILTER "-Autograsp.PowerGrasps*" DISCOVERY_TIMEOUT 60)
gtest_discover_tests(autograsp_test WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TEST_FILTER "Autograsp.PowerGrasps*" DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS once)
# The film camera's and the shutter's commands, a .chan camera against the same camera keyed.
hf_add_gtest(camera_script_test camera_script_test.cpp LIBS hf_shot hf_render hf_script)
hf_add_gtest(resource_limits_test resource_limits_test.cpp LIBS hf_app)
target_compile_definitions(resource_limits_test PRIVATE HF_CLI_PATH="$<TARGET_FILE:handfactory>")  # cli_test_support.h
# The asset policy (issue 19): the loaders directly, and the CLI's errors at the script's commands.
hf_add_gtest(asset_policy_test asset_policy_test.cpp LIBS hf_app nlohmann_json::nlohmann_json CLI)
hf_add_gtest(farm_test farm_test.cpp LIBS hf_app nlohmann_json::nlohmann_json CLI)
# What leaves the program, checked to the end (issue 19; tests/output_test_support.h): whole files
# and full disks, signals, the command line's checks (CLI11's validators directly).
find_package(CLI11 REQUIRED)
hf_add_gtest(output_files_test output_files_test.cpp LIBS hf_app nlohmann_json::nlohmann_json CLI)
hf_add_gtest(signals_test signals_test.cpp LIBS hf_app CLI)
hf_add_gtest(cli_checks_test cli_checks_test.cpp LIBS hf_app CLI11::CLI11 CLI)
# The CLI (hf_app): where frames go in-process; each subcommand, in-process and as the real
# executable (tests/cli_test_support.h). pose and facets print JSON, read back with the library
# that writes it.
hf_add_gtest(frame_output_test frame_output_test.cpp LIBS hf_app)
hf_add_gtest(render_command_test render_command_test.cpp LIBS hf_app CLI)
# Cryptomatte, decoded from the specification by the test itself (OpenImageIO, JSON).
hf_add_gtest(cryptomatte_test cryptomatte_test.cpp LIBS hf_app hf_render nlohmann_json::nlohmann_json CLI)
hf_add_gtest(check_command_test check_command_test.cpp LIBS hf_app CLI)
hf_add_gtest(mesh_command_test mesh_command_test.cpp LIBS hf_app nlohmann_json::nlohmann_json TBB::tbb CLI)
hf_add_gtest(pose_command_test pose_command_test.cpp LIBS hf_app nlohmann_json::nlohmann_json CLI)
hf_add_gtest(cli_test cli_test.cpp LIBS hf_app nlohmann_json::nlohmann_json CLI)
# movie and contact-sheet: sequences written with OpenImageIO, the MP4s read back with ffprobe and
# decoded with ffmpeg (Debian's ffmpeg package).
hf_add_gtest(movie_test movie_test.cpp LIBS hf_app OpenImageIO::OpenImageIO CLI)

# The acceptance rules of issue 20 on the source tree (file and function length, link lines that
# match the includes): `ctest -L shape`.
hf_add_gtest(code_shape_test code_shape_test.cpp LABELS shape)

# Golden tests: every script in scripts/ against its references in golden/.
file(GLOB golden_scripts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/*.hf)
foreach(script IN LISTS golden_scripts)
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME golden.${name}
           COMMAND ${CMAKE_COMMAND} -DHF=$<TARGET_FILE:handfactory> -DSCRIPT=${script}
                   -DGOLDEN_DIR=${PROJECT_SOURCE_DIR}/golden -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR}/golden
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/golden_test.cmake)
  set_tests_properties(golden.${name} PROPERTIES LABELS golden)
endforeach()

# The render farm end to end on a real one-node Slurm cluster that the test starts and stops
# (tests/farm/slurm_test.sh; needs root and Debian's slurm-wlm and munge, which tools/setup.sh
# installs). Serial: its tasks need the machine's cores to themselves for the kill to land mid-task.
add_test(NAME farm.slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm/slurm_test.sh $<TARGET_FILE:handfactory> ${PROJECT_SOURCE_DIR})
set_tests_properties(farm.slurm PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE LABELS farm)
# The export stage and `handfactory export` (docs/interop.md): the .glb read back with tinygltf
# against the shot, the Khronos glTF-Validator (tools/gltf-validator), bytes per frame, Blender's
# import where Blender is installed, the command's bad inputs.
hf_add_gtest(export_test export_test.cpp LIBS hf_export hf_app hf_shot hf_render TinyGLTF::TinyGLTF CLI)
# Captured motion in: glTF animation clips of the WebXR hand written from known angles
# (tools/clip_glb.h), imported as joint keys, through the script, pose and check (CLI).
hf_add_gtest(motion_import_test motion_import_test.cpp LIBS hf_shot hf_hand hf_app TinyGLTF::TinyGLTF CLI)
