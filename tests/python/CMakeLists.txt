# The Python module's unittest cases, one ctest entry each (Python.<case>).
if(TARGET darkslam_python)
  foreach(case same_trajectory_as_cli track_details_and_threaded_run enhance evaluate_gives_the_fields_of_eval_json
               bad_input_is_a_clear_error readme_example)
    add_test(NAME Python.${case}
             COMMAND ${Python_EXECUTABLE} -m unittest -v test_darkslam.DarkSlamTest.test_${case}
             WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
    set_tests_properties(Python.${case} PROPERTIES TIMEOUT 300 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;DARKSLAM_EXE=$<TARGET_FILE:darkslam>;DARKSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
