# Stage 5: deformation of the hand surface: the JLD operators (the default), linear blend skinning,
# dual-quaternion skinning and the rigid covering (baselines).
add_library(hf_jld STATIC segments.cpp rigid.cpp jld.cpp jld_bind.cpp jld_plan.cpp jld_samples.cpp jld_thumb_web.cpp lbs.cpp dqs.cpp finger_contact.cpp nearest_vertex.cpp palm_contact.cpp volume_restore.cpp metrics.cpp)
target_link_libraries(hf_jld PUBLIC hf_core hf_script hf_anim hf_skeleton hf_hand)
hf_target_defaults(hf_jld)
# The per-vertex loop (jld.cpp) vectorises only without errno and trap semantics (no value changes:
# the same flags as the renderer's shading); the binding, which came out of jld.cpp, keeps them too
# so that it compiles as it did; so does the DQS loop (dqs.cpp).
set_source_files_properties(jld.cpp jld_thumb_web.cpp jld_bind.cpp dqs.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
# jld.cpp's batch loop also has an AVX2 version, chosen at run time, that must give the baseline's
# bits: no contraction into fused multiply-adds, whatever the target.
set_source_files_properties(jld.cpp jld_samples.cpp jld_thumb_web.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
# The nearest-vertex search must give the plain scan's answer to the bit: its box distances and the
# squared distances are the same sums, never contracted.
set_source_files_properties(nearest_vertex.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
