# The Python module `darkslam` (build/python/darkslam*.so; PYTHONPATH=build/python).
pybind11_add_module(darkslam_python MODULE NO_EXTRAS module.cpp)
target_link_libraries(darkslam_python PRIVATE DarkSLAM::darkslam fmt::fmt)
darkslam_target_flags(darkslam_python)
set_target_properties(darkslam_python PROPERTIES
  OUTPUT_NAME darkslam
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python"
  INSTALL_RPATH "$ORIGIN/../..")
install(TARGETS darkslam_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages)
