# Laws that break the contract on purpose (faulty_laws.cpp), each a library of its own in
# build/lib/test_laws: libfaulty_<fault>.so, all of them naming their law "faulty".
set(HIL_TEST_LAWS_DIR ${CMAKE_BINARY_DIR}/lib/test_laws)
foreach(fault none allocates throws nan crashes no_symbol abi bad_key refuses ctor_throws)
  add_library(faulty_${fault} MODULE faulty_laws.cpp)
  target_link_libraries(faulty_${fault} PRIVATE ehs_hil::control)
  string(TOUPPER ${fault} FAULT)
  target_compile_definitions(faulty_${fault} PRIVATE FAULT_${FAULT})
  set_target_properties(faulty_${fault} PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                   LIBRARY_OUTPUT_DIRECTORY ${HIL_TEST_LAWS_DIR})
endforeach()
# A law writing two command signals (tests/integration/test_signal_laws.py).
add_library(two_commands MODULE two_commands.cpp)
target_link_libraries(two_commands PRIVATE ehs_hil::control)
set_target_properties(two_commands PROPERTIES CXX_VISIBILITY_PRESET hidden
                                              LIBRARY_OUTPUT_DIRECTORY ${HIL_TEST_LAWS_DIR})
# A law tracking a reference of its own on p_a (tests/integration/test_signal_laws.py).
add_library(pressure_tracker MODULE pressure_tracker.cpp)
target_link_libraries(pressure_tracker PRIVATE ehs_hil::control)
set_target_properties(pressure_tracker PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                  LIBRARY_OUTPUT_DIRECTORY ${HIL_TEST_LAWS_DIR})
