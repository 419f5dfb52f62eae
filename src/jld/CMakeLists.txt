# Stage 5: deformation of the hand surface (rigid covering now; the JLD operators next).
add_library(hf_jld STATIC rigid.cpp)
target_link_libraries(hf_jld PUBLIC hf_model hf_skeleton)
hf_target_defaults(hf_jld)
