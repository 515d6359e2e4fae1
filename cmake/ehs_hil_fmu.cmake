# ehs_hil_add_fmu(NAME SOURCES... [LINK libs...] [OUTPUT_DIR dir] [LINK_OPTIONS opts...]): a
# co-simulation FMU written with fmi/fmu_slave_export.hpp. Builds the binary NAME.so, writes its
# modelDescription.xml from the binary itself (fmu_describe), and zips both into
# OUTPUT_DIR/NAME.fmu (default: build/fmus), the archive FMI 2.0 specifies:
#   modelDescription.xml, binaries/linux64/NAME.so
function(ehs_hil_add_fmu name)
  cmake_parse_arguments(F "" "OUTPUT_DIR" "SOURCES;LINK;LINK_OPTIONS" ${ARGN})
  if(NOT F_OUTPUT_DIR)
    set(F_OUTPUT_DIR ${CMAKE_BINARY_DIR}/fmus)
  endif()
  set(stage ${CMAKE_CURRENT_BINARY_DIR}/${name}_fmu)
  add_library(${name} MODULE ${F_SOURCES})
  target_link_libraries(${name} PRIVATE hil::fmi_slave ${F_LINK})
  target_link_options(${name} PRIVATE ${F_LINK_OPTIONS})
  set_target_properties(${name} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                        LIBRARY_OUTPUT_DIRECTORY ${stage}/binaries/linux64)
  set(fmu ${F_OUTPUT_DIR}/${name}.fmu)
  add_custom_command(
    OUTPUT ${fmu}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${F_OUTPUT_DIR}
    COMMAND fmu_describe $<TARGET_FILE:${name}> ${stage}/modelDescription.xml
    COMMAND ${CMAKE_COMMAND} -E rm -f ${fmu}
    COMMAND ${CMAKE_COMMAND} -E tar cf ${fmu} --format=zip modelDescription.xml binaries
    WORKING_DIRECTORY ${stage}
    DEPENDS ${name} fmu_describe
    COMMENT "FMU ${name}.fmu")
  add_custom_target(${name}_fmu ALL DEPENDS ${fmu})
endfunction()
