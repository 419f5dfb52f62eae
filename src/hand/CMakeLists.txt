# hand stage: the hand surfaces bound to the skeleton: the procedural default hand (built around
# the rest skeleton, with its landmarks), skinned glTF hands (read with the mesh stage's
# gltf_document.h) and their rigging onto the paper's skeleton.
add_library(hf_hand STATIC
  procedural_hand.cpp
  landmarks.cpp
  skinned_gltf.cpp
  hand_rig.cpp
  gltf_clip.cpp
  motion_import.cpp)
target_link_libraries(hf_hand PUBLIC hf_mesh hf_skeleton hf_script PRIVATE TinyGLTF::TinyGLTF)
hf_target_defaults(hf_hand)
