# Stage 6: grasping. Objects held by a joint over time (OBJECTS), a hand vertex against an object's
# facet (the distance process), and the AUTO_* contact solvers (dichotomous search of one joint's
# flexion with the single-vertex JLD deform); penetration measured both ways (Embree queries on the
# caller's device).
add_library(hf_grasp STATIC attachment.cpp contact.cpp intersection.cpp penetration.cpp)
target_link_libraries(hf_grasp PUBLIC hf_jld hf_hand hf_mesh hf_skeleton hf_anim hf_script PRIVATE TBB::tbb)
hf_target_defaults(hf_grasp)
