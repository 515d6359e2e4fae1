# hil::recording - the run's recordings beside the CSV (MCAP, HDF5), written by the recorders'
# non-real-time drains: record layouts (columns' types, units, groups), the two writers and the
# record in memory a sweep's worker hands over.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(ZLIB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(hil_recording record_layout.cpp mcap_writer.cpp mcap_schema.cpp hdf5_writer.cpp
                          recording_reader.cpp hdf5_reader.cpp memory_record.cpp)
add_library(hil::recording ALIAS hil_recording)
target_link_libraries(hil_recording PUBLIC hil::core PRIVATE PkgConfig::ZSTD ZLIB::ZLIB
                                                              ${HDF5_C_LIBRARIES})
target_include_directories(hil_recording PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(hil_recording PRIVATE ${HDF5_C_DEFINITIONS})
hil_folder_includes(hil_recording recording)
