# Stage 2: Program tracks -> values at a time.
add_library(hf_anim STATIC spline.cpp timeline.cpp pose.cpp)
target_link_libraries(hf_anim PUBLIC hf_script)
hf_target_defaults(hf_anim)
