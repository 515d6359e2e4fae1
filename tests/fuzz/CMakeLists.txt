# libFuzzer targets (clang, HIL_FUZZ=ON; scripts/fuzz.sh builds and runs them).
foreach(name IN ITEMS fuzz_config fuzz_shm_header fuzz_recording)
  add_executable(${name} ${name}.cpp)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE HIL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
target_link_libraries(fuzz_config PRIVATE hil::rig)
target_link_libraries(fuzz_shm_header PRIVATE hil::daq)
target_link_libraries(fuzz_recording PRIVATE hil::recording hil_scope_stream)
