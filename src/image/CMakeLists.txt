# image stage: writes rendered frames (EXR, PNG) atomically, reads images back, and compares them
# the way OpenImageIO's idiff does.
add_library(hf_image STATIC
  image_io.cpp
  exr_header.cpp
  file_check.cpp
  temporary_files.cpp
  srgb.cpp
  compare.cpp
  cryptomatte_exr.cpp)
hf_target_defaults(hf_image)
# OpenImageIO is public because callers (the tests) inspect written files through it; it brings
# OpenImageIO_Util along itself.
target_link_libraries(hf_image PUBLIC hf_core hf_render OpenImageIO::OpenImageIO)
# EXRs are written with OpenEXR directly (image_io.cpp says why).
target_link_libraries(hf_image PRIVATE OpenEXR::OpenEXR TBB::tbb)
