include(GoogleTest)

# One test binary per module; labels let a developer run a part (ctest -L unit).
function(hil_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  hil_folder_includes(${name} tests)
  target_compile_definitions(${name} PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             HIL_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 30)
endfunction()

hil_test(test_plant LABEL unit SOURCES test_plant.cpp LIBS hil::plant)
hil_test(test_multi_axis LABEL unit SOURCES test_multi_axis.cpp LIBS hil::multi_axis)
hil_test(test_control LABEL unit SOURCES test_control.cpp LIBS hil::control)
hil_test(test_loop_timing LABEL unit SOURCES test_loop_timing.cpp LIBS hil::control)
hil_test(test_sensor_guard LABEL unit SOURCES test_sensor_guard.cpp LIBS hil::control)
hil_test(test_config LABEL unit SOURCES test_config.cpp LIBS hil::rig)
hil_test(test_signal_table LABEL unit SOURCES test_signal_table.cpp LIBS hil::rig)
hil_test(test_law_wiring LABEL unit SOURCES test_law_wiring.cpp LIBS hil::rig)
hil_test(test_run_timing LABEL unit SOURCES test_run_timing.cpp LIBS hil::rig)
hil_test(test_dds_config LABEL unit SOURCES test_dds_config.cpp LIBS hil::dds hil::experiment)
hil_test(test_recorder LABEL unit SOURCES test_recorder.cpp LIBS hil::rig)
hil_test(test_recording LABEL unit SOURCES test_recording.cpp LIBS hil::recording)
hil_test(test_foxglove_session LABEL unit SOURCES test_foxglove_session.cpp LIBS hil_scope_stream)
# Laws that break the contract on purpose, for test_laws and test_no_alloc.
add_subdirectory(laws)
# FMUs that break the contract on purpose, for test_fmi and the integration tests.
add_subdirectory(fmus)
hil_test(test_fmi LABEL unit SOURCES test_fmi.cpp
         LIBS hil::plant_fmu hil::control_fmu hil::experiment PkgConfig::LIBZIP)
add_dependencies(test_fmi ehs_cylinder_fmu pid_law_fmu faulty_plant_fmu hidden_do_step_fmu)
hil_test(test_rig_fmus LABEL unit SOURCES test_rig_fmus.cpp
         LIBS hil::plant_fmu hil::control_fmu hil::experiment PkgConfig::LIBZIP)
add_dependencies(test_rig_fmus ehs_cylinder_fmu pid_law_fmu faulty_plant_fmu)
hil_test(test_laws LABEL unit SOURCES test_laws.cpp LIBS hil::rig)
add_dependencies(test_laws faulty_none faulty_allocates faulty_throws faulty_nan faulty_crashes faulty_no_symbol
                 faulty_abi faulty_bad_key faulty_refuses faulty_ctor_throws sliding_mode adrc)

add_executable(shm_peer shm_peer.cpp)
target_link_libraries(shm_peer PRIVATE hil::shm)
hil_folder_includes(shm_peer tests)
hil_test(test_shm LABEL unit SOURCES test_shm.cpp LIBS hil::shm)
add_dependencies(test_shm shm_peer)

# The ring under ThreadSanitizer, whatever the main build's flags (header-only code); an
# AddressSanitizer build cannot link it (the two sanitizers exclude each other).
if(NOT HIL_SANITIZE)
add_executable(test_ring_tsan test_ring_tsan.cpp)
hil_folder_includes(test_ring_tsan tests)
target_include_directories(test_ring_tsan PRIVATE $<TARGET_PROPERTY:hil_shm,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_options(test_ring_tsan PRIVATE -fsanitize=thread -O1 -g)
target_link_options(test_ring_tsan PRIVATE -fsanitize=thread)
add_test(NAME ring_under_tsan COMMAND test_ring_tsan)
set_tests_properties(ring_under_tsan PROPERTIES LABELS unit
                     ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1 exitcode=66")
endif()
# The controller's re-attaching wire while the plant restarts, under each sanitizer in turn:
# its sources built again with the sanitizer's flags, whatever the main build's.
set(HIL_REATTACH_SOURCES test_reattach_sanitized.cpp ${PROJECT_SOURCE_DIR}/shm/segment.cpp
    ${PROJECT_SOURCE_DIR}/daq/analog_channel.cpp ${PROJECT_SOURCE_DIR}/daq/adc_model.cpp
    ${PROJECT_SOURCE_DIR}/daq/virtual_wire.cpp ${PROJECT_SOURCE_DIR}/daq/reattaching_wire.cpp)
# (Not in a sanitized main build, whose flags would join these.)
if(NOT HIL_SANITIZE AND NOT HIL_TSAN)
foreach(san IN ITEMS thread address)
  add_executable(test_reattach_${san} ${HIL_REATTACH_SOURCES})
  hil_folder_includes(test_reattach_${san} tests)
  target_include_directories(test_reattach_${san} PRIVATE
    $<TARGET_PROPERTY:hil_daq,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(test_reattach_${san} PRIVATE hil::core Boost::headers Threads::Threads rt)
  target_compile_definitions(test_reattach_${san} PRIVATE HIL_HAVE_COMEDI=0)
  target_compile_options(test_reattach_${san} PRIVATE -fsanitize=${san} -O1 -g)
  target_link_options(test_reattach_${san} PRIVATE -fsanitize=${san})
  add_test(NAME reattach_under_${san}_sanitizer COMMAND test_reattach_${san})
  set_tests_properties(reattach_under_${san}_sanitizer PROPERTIES LABELS unit TIMEOUT 300
    ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1 exitcode=66;ASAN_OPTIONS=halt_on_error=1 detect_leaks=1")
endforeach()
endif()
hil_test(test_daq LABEL unit SOURCES test_daq.cpp LIBS hil::daq hil::dds)
hil_test(test_closed_loop LABEL unit SOURCES test_closed_loop.cpp LIBS hil::plant hil::control hil::daq)
hil_test(test_identification LABEL unit SOURCES test_identification.cpp LIBS hil::plant hil::control hil::daq)
hil_test(test_rls_numerics LABEL unit SOURCES test_rls_numerics.cpp LIBS hil::control)

# Integration and fault tests: the real executables over the real wire, driven by Python
# (Debian's interpreter, which has numpy for the run summaries).
find_program(HIL_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT HIL_PYTHON)
  find_program(HIL_PYTHON NAMES python3 REQUIRED)
endif()
foreach(t IN ITEMS rig_runs:integration lockstep_runs:integration faults:fault sensor_faults:fault
                bad_input:fault daq_selftest:integration
                sweep:integration scope:integration scope_abuse:integration console:integration dds:integration
                laws:integration law_guide:integration scorecard:integration slurm:integration slurm_nodes:integration
                fmi:integration fmu_master:integration signals:integration signal_laws:integration
                recordings:integration replay:integration foxglove:integration
                multi_axis:integration)
  string(REPLACE ":" ";" parts ${t})
  list(GET parts 0 name)
  list(GET parts 1 label)
  add_test(NAME ${name} COMMAND ${HIL_PYTHON} -W ignore ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_${name}.py)
  # Skipped, not passed (hil_rig.main: 77): the scope's page without Chromium, a real-time
  # run on a machine that stalled all the time.
  set_tests_properties(${name} PROPERTIES LABELS ${label} TIMEOUT 300 RUN_SERIAL TRUE
    SKIP_RETURN_CODE 77
    ENVIRONMENT "HIL_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};HIL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()

# A short, bounded libFuzzer pass over the config loader and the shared-memory header
# validation (a clang build in build-fuzz/; scripts/fuzz.sh --runs 0 --time 600 for a long one).
find_program(HIL_CLANGXX clang++)
if(HIL_CLANGXX)
  add_test(NAME fuzz_short COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --runs 2000)
  set_tests_properties(fuzz_short PROPERTIES LABELS fault TIMEOUT 900 RUN_SERIAL TRUE)
endif()
hil_test(test_no_alloc LABEL unit SOURCES test_no_alloc.cpp
         LIBS hil::plant_process hil::controller_process hil::allocation_counter)
# The test replaces operator new/delete with malloc/free; GCC 12 then sees its own inlined
# new beside a free() and warns falsely.
target_compile_options(test_no_alloc PRIVATE -Wno-mismatched-new-delete)
add_dependencies(test_no_alloc faulty_none faulty_allocates sliding_mode adrc)
hil_test(test_no_alloc_fmu LABEL unit SOURCES test_no_alloc_fmu.cpp
         LIBS hil::plant_fmu hil::control_fmu hil::allocation_counter)
target_compile_options(test_no_alloc_fmu PRIVATE -Wno-mismatched-new-delete)
add_dependencies(test_no_alloc_fmu ehs_cylinder_fmu pid_law_fmu)
