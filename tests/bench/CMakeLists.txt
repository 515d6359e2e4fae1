# Benchmarks: figures, not tests (recorded in docs/benchmarks.md).
add_executable(shm_bench shm_bench.cpp)
target_link_libraries(shm_bench PRIVATE hil::shm)
add_executable(bench_step bench_step.cpp)
target_link_libraries(bench_step PRIVATE hil::plant hil::control hil::daq benchmark::benchmark)
