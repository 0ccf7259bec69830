darkslam_module(bench
  SOURCES process_pool.cpp suite.cpp data.cpp records.cpp score.cpp report.cpp plots.cpp precompute.cpp plan.cpp jobs.cpp
          cluster.cpp runner.cpp
  DEPS darkslam::common darkslam::io darkslam::enhance darkslam::eval darkslam::sim
       nlohmann_json::nlohmann_json yaml-cpp spdlog::spdlog)
