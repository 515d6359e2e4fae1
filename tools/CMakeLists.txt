# hil::allocation_counter - operator new counted on the calling thread (an object library: it
# replaces the global allocation functions, so only the binaries that link it have them: the
# no-allocation tests and law_check).
add_library(hil_allocation_counter OBJECT allocation_counter.cpp)
add_library(hil::allocation_counter ALIAS hil_allocation_counter)
hil_folder_includes(hil_allocation_counter tools)
# Replaced with malloc/free; GCC 12 then sees its own inlined new beside a free() and warns
# falsely.
target_compile_options(hil_allocation_counter PRIVATE -Wno-mismatched-new-delete)

# law_check - a law library run through a recorded run's measurements under the allocation
# counter, each step timed (docs/laws.md); installed beside the rig's executables.
add_executable(law_check law_check.cpp)
target_link_libraries(law_check PRIVATE hil::rig hil::allocation_counter CLI11::CLI11)
target_compile_options(law_check PRIVATE -Wno-mismatched-new-delete)

# The recorded runs law_check and replay read (recording/recording_reader.hpp, by the table).
add_library(hil_recorded_run STATIC recorded_run.cpp)
target_link_libraries(hil_recorded_run PUBLIC hil::rig)
hil_folder_includes(hil_recorded_run tools)
target_link_libraries(law_check PRIVATE hil_recorded_run)

# replay - a law through a recording's sensor values, offline (scripts/replay.sh).
add_executable(replay replay.cpp)
target_link_libraries(replay PRIVATE hil_recorded_run CLI11::CLI11)
