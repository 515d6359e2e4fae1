# FMUs that break the contract on purpose, for test_fmi and the integration tests: one whose
# step fails at a set time, and the same without fmi2DoStep in its binary. Into build/fmus/test.
set(out ${CMAKE_BINARY_DIR}/fmus/test)
ehs_hil_add_fmu(faulty_plant SOURCES faulty_plant.cpp OUTPUT_DIR ${out})
target_compile_definitions(faulty_plant PRIVATE FAULTY_IDENTIFIER="faulty_plant")
ehs_hil_add_fmu(hidden_do_step SOURCES faulty_plant.cpp OUTPUT_DIR ${out}
                LINK_OPTIONS -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/hide_do_step.map)
target_compile_definitions(hidden_do_step PRIVATE FAULTY_IDENTIFIER="hidden_do_step")
