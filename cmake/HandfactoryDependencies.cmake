# Every dependency comes from Debian 12's packages through its CMake config.
find_package(embree 3.13 REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(Imath REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
# The CLI's farm support: JSON-lines frame records and their files' SHA-256 (libssl-dev).
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# The grasp stage's force-closure metric: the 6-D convex hull of the contact wrenches (libqhull-dev,
# the reentrant library Qhull::qhull_r).
find_package(Qhull REQUIRED)

# Debian's OpenImageIO target names /usr/include/opencv4, which does not exist unless OpenCV is
# installed; CMake refuses a missing include directory, so drop it rather than pull in OpenCV.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    list(FILTER dirs EXCLUDE REGEX "opencv4")
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${dirs}")
  endif()
endforeach()

if(HF_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(HF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
