# ehs_hil_add_law(NAME SOURCES...): a control law as the controller loads it, a shared library
# lib<NAME>.so linking ehs_hil::control, exporting only its entry point (HIL_EXPORT_LAW),
# installed into lib/ehs_hil/laws. Used by the tree's laws/ and, through the installed
# package, by a law outside it. In the tree it builds into HIL_LAWS_OUTPUT.
function(ehs_hil_add_law name)
  add_library(${name} MODULE ${ARGN})
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_link_libraries(${name} PRIVATE ehs_hil::control)
  set_target_properties(${name} PROPERTIES CXX_VISIBILITY_PRESET hidden)
  if(DEFINED HIL_LAWS_OUTPUT)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${HIL_LAWS_OUTPUT})
  endif()
  install(TARGETS ${name} LIBRARY DESTINATION lib/ehs_hil/laws)
endfunction()

# ehs_hil_add_law_check(NAME RUN_FOLDER [SET key=value ...]): a test of the law's own project
# (enable_testing() first) that runs law_check on lib<NAME>.so through the recorded run in
# RUN_FOLDER (its config.toml and controller.csv): it fails when the law allocates, throws or
# returns a non-finite current in the loop, and prints its step time.
function(ehs_hil_add_law_check name run)
  cmake_parse_arguments(C "" "" "SET" ${ARGN})
  if(TARGET law_check)
    set(exe $<TARGET_FILE:law_check>)  # in the rig's tree
  else()
    set(exe ${EHS_HIL_LAW_CHECK})
  endif()
  set(sets)
  foreach(s IN LISTS C_SET)
    list(APPEND sets --set ${s})
  endforeach()
  add_test(NAME ${name}_law_check
           COMMAND ${exe} --run ${run} --law ${name} --law-library $<TARGET_FILE:${name}> ${sets})
endfunction()
