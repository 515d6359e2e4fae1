cmake_minimum_required(VERSION 3.25)
project(ehs_hil_law_multi_axis LANGUAGES CXX)
if(NOT TARGET ehs_hil::control)
  find_package(ehs_hil 0.1 REQUIRED)  # outside the rig's tree: the installed package
endif()
# One source, four laws: the Stewart platform's six legs and the beam's two, each decentralised
# (the paper's backstepping per leg) and coupled (the body's model through the Jacobian).
foreach(law stewart_backstepping stewart_coupled beam_backstepping beam_coupled)
  ehs_hil_add_law(${law} multi_axis_law.cpp)
  target_link_libraries(${law} PRIVATE ehs_hil::multi_axis)
endforeach()
target_compile_definitions(stewart_coupled PRIVATE MULTI_AXIS_COUPLED)
target_compile_definitions(beam_backstepping PRIVATE MULTI_AXIS_BEAM)
target_compile_definitions(beam_coupled PRIVATE MULTI_AXIS_BEAM MULTI_AXIS_COUPLED)
