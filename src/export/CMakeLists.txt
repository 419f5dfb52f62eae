# export stage: a shot written out for other tools, as one glTF 2.0 binary (gltf_export.h): the
# hands' deformed skin as morph targets (one per frame), objects, camera and lights as nodes and
# node animation, materials as metallic-roughness. Beside render, after shot: it reads a posed
# Shot, never the CLI. glb_builder.h (buffers, accessors, materials) is internal to it and the only
# place that includes tinygltf, which is linked privately.
add_library(hf_export STATIC gltf_export.cpp glb_builder.cpp)
target_link_libraries(hf_export PUBLIC hf_core hf_shot hf_mesh hf_render hf_script PRIVATE hf_image TinyGLTF::TinyGLTF)
hf_target_defaults(hf_export)
