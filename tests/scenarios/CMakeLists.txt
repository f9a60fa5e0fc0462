myodem_add_test(test_single_fiber SOURCES test_single_fiber.cc LABELS scenarios)
myodem_add_test(test_quasi_static SOURCES test_quasi_static.cc LABELS scenarios)
myodem_add_test(test_architectures SOURCES test_architectures.cc LABELS scenarios)

# scripts/max_isometric_force.py refuses a --set that no scenario declares
# before it runs anything (a typo would otherwise fail every run): exit 1,
# the parameter named, and no --out folder made (refused_set_check.py; a
# pass regular expression alone would ignore the exit status and the folder)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME scripts.max_isometric_force_refuses_unknown_set
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/refused_set_check.py
            --script ${PROJECT_SOURCE_DIR}/scripts/max_isometric_force.py
            --build ${PROJECT_BINARY_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/refused_set_check)
  set_tests_properties(scripts.max_isometric_force_refuses_unknown_set PROPERTIES LABELS scenarios)
endif()

# scripts/fiber_strain_profile.py counts the overstretched fiber springs of a
# localised chain as ActiveFiberLaw does, bins every spring once, and refuses
# an unknown family
if(Python3_Interpreter_FOUND)
  add_test(NAME scripts.fiber_strain_profile
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/fiber_strain_profile_check.py
            --myodem $<TARGET_FILE:myodem> --source ${PROJECT_SOURCE_DIR}
            --work ${CMAKE_CURRENT_BINARY_DIR}/fiber_strain_profile)
  set_tests_properties(scripts.fiber_strain_profile PROPERTIES LABELS scenarios)
endif()

# scripts/force_paths_plot.py draws a run's force_paths.csv: one bar per
# plugin with the file's value, the ones that do not touch a set left out,
# the total last; bad input refused (force_paths_plot_check.py)
if(Python3_Interpreter_FOUND)
  add_test(NAME scripts.force_paths_plot
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/force_paths_plot_check.py
            --myodem $<TARGET_FILE:myodem> --source ${PROJECT_SOURCE_DIR}
            --work ${CMAKE_CURRENT_BINARY_DIR}/force_paths_plot)
  set_tests_properties(scripts.force_paths_plot PROPERTIES LABELS scenarios)
endif()
