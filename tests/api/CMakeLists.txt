# The public API as users see it: a test program linked with libdarkslam.so (and the test
# helpers), a program built against the installed package, and the Python module.
add_executable(test_api test_api.cpp)
target_link_libraries(test_api PRIVATE DarkSLAM::darkslam darkslam_test_support nlohmann_json::nlohmann_json
                                       fmt::fmt GTest::gtest_main)
darkslam_target_flags(test_api)
gtest_discover_tests(test_api DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")
add_test(NAME Api.InstalledPackageBuildsTheReadmeExample
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/installed_package.sh" "${PROJECT_BINARY_DIR}" "${PROJECT_SOURCE_DIR}"
                 "${Python_EXECUTABLE}")
set_tests_properties(Api.InstalledPackageBuildsTheReadmeExample PROPERTIES TIMEOUT 600)
