# The rig's own laws folder: each subfolder is a control law of its own, a shared library
# built here into build/lib/ehs_hil/laws, where the controller finds it by name
# (controller.law = "sliding_mode"); the same folder builds outside the tree against the
# installed package (find_package(ehs_hil)), which is how a user's law is built.
set(HIL_LAWS_OUTPUT ${CMAKE_BINARY_DIR}/lib/ehs_hil/laws)
include(${PROJECT_SOURCE_DIR}/cmake/ehs_hil_law.cmake)
add_subdirectory(sliding_mode)
add_subdirectory(adrc)
add_subdirectory(single_rod)
add_subdirectory(multi_axis)
