cmake_minimum_required(VERSION 3.25)
project(ehs_hil_law_single_rod LANGUAGES CXX)
if(NOT TARGET ehs_hil::control)
  find_package(ehs_hil 0.1 REQUIRED)  # outside the rig's tree: the installed package
endif()
# One source, two laws: the full sensor set, and position with both pressures and an observer.
ehs_hil_add_law(single_rod_backstepping single_rod.cpp)
ehs_hil_add_law(single_rod_observer single_rod.cpp)
target_compile_definitions(single_rod_observer PRIVATE SINGLE_ROD_OBSERVER)
