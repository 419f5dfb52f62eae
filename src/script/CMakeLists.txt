# Stage 1: .hf text -> tokens -> command records -> Program.
add_library(hf_script STATIC
  source.cpp diagnostics.cpp lexer.cpp parser.cpp keywords.cpp joints.cpp program.cpp
  # The resolver (resolver.h): its shared context, then one file per topic of commands.
  arg_reader.cpp resolve.cpp resolve_scene.cpp resolve_camera.cpp chan_file.cpp resolve_objects.cpp resolve_actors.cpp resolve_grasp.cpp resolve_reach.cpp resolve_autograsp.cpp resolve_motion.cpp resolve_checks.cpp)
target_link_libraries(hf_script PUBLIC hf_core)
hf_target_defaults(hf_script)
