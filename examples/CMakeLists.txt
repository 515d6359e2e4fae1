# Examples: plants and laws as FMI 2.0 co-simulation FMUs, built with fmi/fmu_slave_export.hpp into
# build/fmus (examples/README.md).
add_subdirectory(single_rod_cylinder)
add_subdirectory(pid_law)
