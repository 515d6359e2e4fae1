include(GoogleTest)

# One test binary per module; labels let a developer run a part (ctest -L unit).
function(hil_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             HIL_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 30)
endfunction()

hil_test(test_plant LABEL unit SOURCES test_plant.cpp LIBS hil::plant)
hil_test(test_control LABEL unit SOURCES test_control.cpp LIBS hil::control)
hil_test(test_config LABEL unit SOURCES test_config.cpp LIBS hil::rig)
