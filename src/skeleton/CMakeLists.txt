# Stage 3: Pose -> forward kinematics -> joint frames (world) for both arms and hands.
add_library(hf_skeleton STATIC skeleton.cpp forward_kinematics.cpp)
target_link_libraries(hf_skeleton PUBLIC hf_core hf_script hf_anim)
hf_target_defaults(hf_skeleton)
