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
