# hil::fmi - FMI 2.0 co-simulation FMUs, imported: the archive (libzip), the model description
# (expat), the binary and its functions (dlopen), an instance's life. Depends on core only; the
# plant process runs an FMU plant and the controller an FMU law through it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET GLOBAL libzip)  # GLOBAL: test_fmi writes zips
pkg_check_modules(EXPAT REQUIRED IMPORTED_TARGET expat)
add_library(hil_fmi model_description.cpp fmu_archive.cpp fmu.cpp)
add_library(hil::fmi ALIAS hil_fmi)
target_link_libraries(hil_fmi PUBLIC hil::core PRIVATE PkgConfig::LIBZIP PkgConfig::EXPAT
                      ${CMAKE_DL_LIBS})
hil_folder_includes(hil_fmi fmi)

# hil::fmi_slave - the other side: writing an FMU (fmu_slave*.hpp, header only), and the tool
# that writes an FMU's modelDescription.xml from its binary at build time.
add_library(hil_fmi_slave INTERFACE)
add_library(hil::fmi_slave ALIAS hil_fmi_slave)
hil_folder_includes(hil_fmi_slave fmi)
add_executable(fmu_describe fmu_describe.cpp)
target_link_libraries(fmu_describe PRIVATE ${CMAKE_DL_LIBS})
include(${PROJECT_SOURCE_DIR}/cmake/ehs_hil_fmu.cmake)
# The rig's cylinder as an FMU (built after hil::plant, from the top CMakeLists).
