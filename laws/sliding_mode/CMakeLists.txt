cmake_minimum_required(VERSION 3.25)
project(ehs_hil_law_sliding_mode LANGUAGES CXX)
if(NOT TARGET ehs_hil::control)
  find_package(ehs_hil 0.1 REQUIRED)  # outside the rig's tree: the installed package
endif()
ehs_hil_add_law(sliding_mode sliding_mode.cpp)
# The law contract checked as a test of this project (docs/laws.md): configure with
# -DLAW_CHECK_RUN=<a run folder> and run ctest.
if(LAW_CHECK_RUN)
  enable_testing()
  ehs_hil_add_law_check(sliding_mode ${LAW_CHECK_RUN})
endif()
