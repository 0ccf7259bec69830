darkslam_test(test_eval
  SOURCES test_oracle.cpp test_alignment.cpp test_association.cpp test_correct_rate.cpp test_eval_cli.cpp
  DEPS darkslam::eval nlohmann_json::nlohmann_json)
# The CLI tests run the executable.
add_dependencies(test_eval darkslam)
