include(GoogleTest)

add_library(darkslam_test_support STATIC support/test_support.cpp)
target_include_directories(darkslam_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(darkslam_test_support PUBLIC darkslam::common GTest::gtest)
target_compile_definitions(darkslam_test_support PRIVATE
  DARKSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DARKSLAM_BINARY_DIR="${PROJECT_BINARY_DIR}")
darkslam_target_flags(darkslam_test_support)

# One folder per module; each is owned by the module's author.
foreach(module common io geometry enhance feature place eval sim bench optimize map slam apps api python view)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
# The trainer's tests, when it is built (libtorch found).
if(TARGET darkslam_train)
  add_subdirectory(train)
endif()
