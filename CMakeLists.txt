cmake_minimum_required(VERSION 3.22)
project(DarkSLAM VERSION 0.1.0 LANGUAGES CXX)

# Release by default; users may pick any other build type.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DARKSLAM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DARKSLAM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(DARKSLAM_WERROR "Treat warnings as errors" OFF)
option(DARKSLAM_BUILD_PYTHON "Build the Python module darkslam (needs pybind11-dev and python3-dev)" ON)
option(DARKSLAM_FUZZ "Build the libFuzzer targets in fuzz/ (clang-14 with -fsanitize=fuzzer; scripts/fuzz)" OFF)
option(DARKSLAM_BUILD_TRAINING "Build darkslam-train-enhancer when libtorch is found (scripts/install-deps --train)" ON)
set(DARKSLAM_SANITIZE "" CACHE STRING "Build with a sanitizer: thread, or address (with undefined); scripts/check-sanitizers")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)
# Every module is also linked into the shared library libdarkslam.so (src/api/).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(cmake/darkslam.cmake)
darkslam_find_dependencies()
darkslam_sanitizer_flags()

# Modules, bottom-up (arrows point down only; see ../shared/DESIGN.md).
# A folder that does not exist yet is simply skipped, so later work only adds folders.
set(DARKSLAM_MODULES common io geometry enhance feature place eval sim bench optimize map slam pipeline view)
foreach(module IN LISTS DARKSLAM_MODULES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/CMakeLists.txt")
    add_subdirectory(src/${module})
  endif()
endforeach()

add_subdirectory(src/api)
add_subdirectory(apps/darkslam)
if(DARKSLAM_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  # Debian's interpreter (with python3-numpy), not another one earlier in PATH (pyenv, venvs);
  # -DPython_EXECUTABLE=... picks another.
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
  endif()
  find_package(pybind11 2.10 CONFIG)
  if(pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "pybind11 not found: no Python module (scripts/install-deps installs pybind11-dev)")
  endif()
endif()
if(DARKSLAM_BUILD_TRAINING)
  find_package(Torch QUIET CONFIG)
  if(Torch_FOUND)
    message(STATUS "libtorch ${Torch_VERSION} found: building darkslam-train-enhancer (train/)")
    add_subdirectory(train)
  else()
    message(STATUS "libtorch not found: no darkslam-train-enhancer (scripts/install-deps --train installs libtorch-dev)")
  endif()
endif()
include(cmake/install.cmake)

if(DARKSLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(DARKSLAM_FUZZ OR DARKSLAM_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()

if(DARKSLAM_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
