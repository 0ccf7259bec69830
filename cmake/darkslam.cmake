# Shared build helpers: one set of flags for every target.

macro(darkslam_find_dependencies)
  find_package(Threads REQUIRED)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d dnn ximgproc photo)
  find_package(Ceres 2.1 REQUIRED)
  find_package(yaml-cpp REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(fmt REQUIRED)
  find_package(spdlog REQUIRED)
  find_package(nlohmann_json 3.11 REQUIRED)
  find_package(TBB REQUIRED)
  # The web viewer's HTTP server (src/view/): Debian's libcpp-httplib-dev ships a pkg-config file.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  if(DARKSLAM_BUILD_TESTS)
    find_package(GTest REQUIRED)
  endif()
  if(DARKSLAM_BUILD_BENCHMARKS)
    find_package(benchmark REQUIRED)
  endif()
endmacro()

# Flags applied to every target we own.
function(darkslam_target_flags target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wno-deprecated-enum-enum-conversion)
  # The modules are position-independent (they are linked into libdarkslam.so too); without
  # this, -fPIC would keep GCC from inlining our own non-inline functions within a file.
  target_compile_options(${target} PRIVATE -fno-semantic-interposition)
  if(DARKSLAM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# darkslam_module(NAME SOURCES ... DEPS ...): library darkslam_NAME with include root src/.
function(darkslam_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  set(target darkslam_${name})
  if(ARG_SOURCES)
    add_library(${target} STATIC ${ARG_SOURCES})
    target_include_directories(${target} PUBLIC "${PROJECT_SOURCE_DIR}/src")
    target_link_libraries(${target} PUBLIC ${ARG_DEPS})
    darkslam_target_flags(${target})
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE "${PROJECT_SOURCE_DIR}/src")
    target_link_libraries(${target} INTERFACE ${ARG_DEPS})
  endif()
  add_library(darkslam::${name} ALIAS ${target})
endfunction()

# darkslam_test(NAME SOURCES ... DEPS ... [TIMEOUT S] [SERIAL]): one GoogleTest executable, each
# TEST a ctest entry; SERIAL: its tests run alone (ctest -j), for tests that load both cores.
function(darkslam_test name)
  cmake_parse_arguments(ARG "SERIAL" "TIMEOUT" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} darkslam_test_support GTest::gtest_main GTest::gmock)
  darkslam_target_flags(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set(serial FALSE)
  if(ARG_SERIAL)
    set(serial TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${ARG_TIMEOUT} RUN_SERIAL ${serial}
                       WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")
endfunction()

# DARKSLAM_SANITIZE=thread|address (address also turns on UndefinedBehaviorSanitizer): every
# target of the project is compiled and linked with the sanitizer (scripts/check-sanitizers).
# UBSan does not recover, so a finding ends the program with a non-zero status.
function(darkslam_sanitizer_flags)
  if(DARKSLAM_SANITIZE STREQUAL "thread")
    set(flags -fsanitize=thread)
  elseif(DARKSLAM_SANITIZE STREQUAL "address")
    set(flags -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  elseif(DARKSLAM_SANITIZE)
    message(FATAL_ERROR "DARKSLAM_SANITIZE='${DARKSLAM_SANITIZE}': expected thread or address")
  else()
    return()
  endif()
  message(STATUS "DARKSLAM_SANITIZE=${DARKSLAM_SANITIZE}: ${flags}")
  add_compile_options(${flags} -fno-omit-frame-pointer -g1)
  add_link_options(${flags})
  # DARKSLAM_SANITIZE_THREAD / _ADDRESS for code that must know (GCC and clang also define
  # __SANITIZE_THREAD__ / __SANITIZE_ADDRESS__ or __has_feature).
  string(TOUPPER "${DARKSLAM_SANITIZE}" kind)
  add_compile_definitions(DARKSLAM_SANITIZE_${kind})
endfunction()
