# The CLI on top of the pipeline. hf_app holds the subcommands so tests can run them in-process.
find_package(CLI11 REQUIRED)
add_library(hf_app STATIC frame_list.cpp output_pattern.cpp progress.cpp frame_writer.cpp interrupt.cpp farm.cpp render_command.cpp contacts_command.cpp mesh_command.cpp facets_command.cpp diff_command.cpp pose_command.cpp landmarks_command.cpp export_command.cpp)
target_link_libraries(hf_app PUBLIC hf_core hf_shot hf_export hf_script hf_anim hf_skeleton hf_mesh hf_hand hf_jld hf_grasp hf_render hf_image TBB::tbb
  PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto)
# farm submit falls back to the source tree's farm/slurm/render.sbatch when not installed.
set_source_files_properties(farm.cpp PROPERTIES COMPILE_DEFINITIONS HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hf_target_defaults(hf_app)
# check --contacts' grasps: contacts and force-closure quality per held object, text and JSON.
target_sources(hf_app PRIVATE grasp_report.cpp)
# check's imported animation clips: their residuals per joint.
target_sources(hf_app PRIVATE clip_report.cpp)
# movie and contact-sheet: frame sequences on disk as an MP4 (the ffmpeg program) and a grid image.
target_sources(hf_app PRIVATE frame_sequence.cpp movie_command.cpp contact_sheet_command.cpp)

add_executable(handfactory main.cpp)
target_link_libraries(handfactory PRIVATE hf_app CLI11::CLI11)
hf_target_defaults(handfactory)
