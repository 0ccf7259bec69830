# The darkslam executable. Each subcommand lives in its own cmd_*.cpp and registers itself
# (see command.h), so adding a subcommand is adding a file.
file(GLOB DARKSLAM_COMMAND_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp")
if(NOT TARGET darkslam_ros1_bag)  # bag-gt and make-bag need rosbag_storage (src/io/bag.h)
  list(REMOVE_ITEM DARKSLAM_COMMAND_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/cmd_bag.cpp")
endif()
add_executable(darkslam main.cpp command.cpp ${DARKSLAM_COMMAND_SOURCES})
target_include_directories(darkslam PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
set(DARKSLAM_APP_LIBS darkslam::common darkslam::io darkslam::geometry CLI11::CLI11 spdlog::spdlog opencv_core)
foreach(module enhance feature place eval sim bench optimize map slam pipeline view)
  if(TARGET darkslam_${module})
    list(APPEND DARKSLAM_APP_LIBS darkslam::${module})
  endif()
endforeach()
target_link_libraries(darkslam PRIVATE ${DARKSLAM_APP_LIBS})
darkslam_target_flags(darkslam)
set_target_properties(darkslam PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
# darkslam features (cmd_features.cpp): fundamental-matrix RANSAC and the JSON report.
target_link_libraries(darkslam PRIVATE opencv_calib3d opencv_features2d nlohmann_json::nlohmann_json)
