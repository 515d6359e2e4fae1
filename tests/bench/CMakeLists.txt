# Benchmarks: figures, not tests (recorded in docs/benchmarks.md).
add_executable(shm_bench shm_bench.cpp)
target_link_libraries(shm_bench PRIVATE hil::shm)
# A VM host's stalls made on purpose, to see the real-time tests in them (docs/benchmarks.md).
add_executable(host_weather host_weather.cpp)
target_link_libraries(host_weather PRIVATE CLI11::CLI11 Threads::Threads)
add_executable(bench_step bench_step.cpp)
target_link_libraries(bench_step PRIVATE hil::plant hil::plant_fmu hil::control hil::daq benchmark::benchmark)
target_compile_definitions(bench_step PRIVATE HIL_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(bench_step ehs_cylinder_fmu)
# The iceoryx baseline when Debian's iceoryx is installed (scripts/setup.sh --bench).
find_package(iceoryx_posh QUIET)
if(iceoryx_posh_FOUND)
  target_compile_definitions(shm_bench PRIVATE HIL_HAVE_ICEORYX)
  target_link_libraries(shm_bench PRIVATE iceoryx_posh::iceoryx_posh)
endif()
# The DDS ping-pong (scripts/dds_bench.sh), with the rig's generated types.
if(TARGET hil_wire_idl)
  add_executable(dds_bench dds_bench.cpp)
  target_link_libraries(dds_bench PRIVATE hil::dds hil_wire_idl CycloneDDS::ddsc CLI11::CLI11)
endif()
# The recordings' cost per record on the drain (docs/benchmarks.md).
add_executable(bench_recordings bench_recordings.cpp)
target_link_libraries(bench_recordings PRIVATE hil::rig hil::recording benchmark::benchmark)
