# Google Benchmark programs: each bench_NAME.cpp becomes build/bin/bench_NAME, linked against
# every module library that exists. Figures and the commands that produced them go into
# docs/benchmarks.md.
file(GLOB DARKSLAM_BENCH_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp")
set(DARKSLAM_BENCH_LIBS)
foreach(module common io geometry enhance feature place eval sim optimize map slam pipeline)
  if(TARGET darkslam_${module})
    list(APPEND DARKSLAM_BENCH_LIBS darkslam::${module})
  endif()
endforeach()
foreach(src IN LISTS DARKSLAM_BENCH_SOURCES)
  get_filename_component(name "${src}" NAME_WE)
  add_executable(${name} "${src}")
  target_link_libraries(${name} PRIVATE ${DARKSLAM_BENCH_LIBS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE DARKSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  darkslam_target_flags(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
endforeach()
# bench_api compares the public API (libdarkslam.so) with the pipeline calls of the CLI.
if(TARGET bench_api)
  target_link_libraries(bench_api PRIVATE DarkSLAM::darkslam)
endif()
