# darkslam-train-enhancer: DarkSLAM's own enhancer trained with libtorch (Debian libtorch-dev,
# CPU). Optional: built only when Torch is found, so the SLAM build and CI stay fast without it.
add_library(darkslam_train STATIC generator.cpp discriminator.cpp losses.cpp data.cpp trainer.cpp)
target_include_directories(darkslam_train PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(darkslam_train PUBLIC ${TORCH_LIBRARIES} darkslam::enhance darkslam::sim darkslam::io
                      darkslam::common nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog)
darkslam_target_flags(darkslam_train)

add_executable(darkslam-train-enhancer main.cpp)
target_link_libraries(darkslam-train-enhancer PRIVATE darkslam_train CLI11::CLI11)
darkslam_target_flags(darkslam-train-enhancer)
set_target_properties(darkslam-train-enhancer PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

