# Stage 6: grasping. Objects held by a joint over time (OBJECTS), a hand vertex against an object's
# facet (the distance process), and the AUTO_* contact solvers (dichotomous search of one joint's
# flexion with the single-vertex JLD deform), REACH (the arm's inverse kinematics); penetration measured both ways (Embree queries on the
# caller's device).
add_library(hf_grasp STATIC attachment.cpp autograsp.cpp contact.cpp hand_poser.cpp intersection.cpp object_axis.cpp obstacles.cpp penetration.cpp reach.cpp)
# The contact-aware skin: held objects' pads flattened and bulged (issue 23).
target_sources(hf_grasp PRIVATE contact_skin.cpp)
# What its sources include: core/ (with Imath), script/, anim/, skeleton/, mesh/ (mesh.h,
# embree_device.h), jld/, Embree's rtcore.h (penetration.h); TBB in the .cpp files only.
target_link_libraries(hf_grasp PUBLIC hf_core hf_script hf_anim hf_skeleton hf_mesh hf_jld embree PRIVATE TBB::tbb)
hf_target_defaults(hf_grasp)
# The grasps' contacts on the holding hand's skin (grasp_contacts) and their force-closure quality
# (grasp_quality: the epsilon metric, whose 6-D wrench hull Qhull builds; in the .cpp only).
target_sources(hf_grasp PRIVATE grasp_contacts.cpp grasp_quality.cpp)
target_link_libraries(hf_grasp PRIVATE Qhull::qhull_r)
