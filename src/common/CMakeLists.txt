darkslam_module(common
  SOURCES error.cpp stats.cpp progress.cpp se3.cpp interrupt.cpp data_files.cpp shell.cpp thread_priority.cpp
  DEPS Eigen3::Eigen fmt::fmt ${CMAKE_DL_LIBS})
