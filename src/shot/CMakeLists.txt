# shot stage: a resolved Program turned into per-frame scene state: the hands built, bound and
# deformed, the AUTO_* contacts solved, objects placed and moved with their joints, the camera,
# lights and materials, the render settings and each frame's metadata; the posed skin measured
# (skin_inspection.h, for check --mesh). The CLI, the benchmarks and
# the tests all build their frames through it.
add_library(hf_shot STATIC shot.cpp shot_hands.cpp shot_motion.cpp shot_scene.cpp frame_setup.cpp skin_inspection.cpp)
target_link_libraries(hf_shot PUBLIC hf_core hf_script hf_anim hf_skeleton hf_mesh hf_hand hf_jld hf_grasp hf_render hf_image PRIVATE hf_parallel TBB::tbb)
hf_target_defaults(hf_shot)
