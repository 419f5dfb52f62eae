# Stage 1: .hf text -> tokens -> command records -> Program.
add_library(hf_script STATIC source.cpp diagnostics.cpp lexer.cpp parser.cpp resolve.cpp keywords.cpp joints.cpp)
target_link_libraries(hf_script PUBLIC hf_core)
hf_target_defaults(hf_script)
