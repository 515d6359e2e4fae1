cmake_minimum_required(VERSION 3.25)
project(ehs_hil VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HIL_WERROR "Treat warnings as errors (on under CI)" OFF)
option(HIL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HIL_TSAN "Build with ThreadSanitizer" OFF)
option(HIL_BUILD_TESTS "Build the test suite" ON)
option(HIL_BUILD_BENCH "Build the benchmarks" ON)
option(HIL_FUZZ "Build the libFuzzer targets (clang only; see scripts/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(HIL_WERROR)
  add_compile_options(-Werror)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12's flow-sensitive warnings fire inside libstdc++'s own inlined code
    # (std::string's small buffer) at -O2/-O3; they stay warnings, not errors.
    add_compile_options(-Wno-error=maybe-uninitialized -Wno-error=stringop-overflow
                        -Wno-error=array-bounds -Wno-error=restrict)
  endif()
endif()
if(HIL_SANITIZE AND HIL_TSAN)
  message(FATAL_ERROR "HIL_SANITIZE and HIL_TSAN cannot be combined")
endif()
if(HIL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HIL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HIL_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HIL_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(spdlog REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# Optional: without comedilib the build has no DAQ card backend (daq/CMakeLists.txt).
find_library(COMEDI_LIBRARY comedi)
find_path(COMEDI_INCLUDE_DIR comedilib.h)

# Each library publishes only its own folder: build/include/<folder>/ holds one link,
# <folder> -> the source folder, so "shm/segment.hpp" resolves only for targets that link
# hil::shm (directly or through a dependency). A target can include only what it links.
function(hil_folder_includes target folder)
  set(dir ${CMAKE_BINARY_DIR}/include/${folder})
  if(NOT EXISTS ${dir}/${folder})
    get_filename_component(parent ${dir}/${folder} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${dir}/${folder} SYMBOLIC)
  endif()
  get_target_property(type ${target} TYPE)
  # Installed, the exported libraries' headers sit under include/ehs_hil (cmake/install.cmake).
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE $<BUILD_INTERFACE:${dir}>
                                                   $<INSTALL_INTERFACE:include/ehs_hil>)
  elseif(type STREQUAL "EXECUTABLE")
    target_include_directories(${target} PRIVATE ${dir})
  else()
    target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${dir}>
                                                $<INSTALL_INTERFACE:include/ehs_hil>)
  endif()
endfunction()

# Dependencies point one way, a folder a target: core <- shm <- daq <- experiment <- rig <-
# {plant_process, controller_process}, each with its executable; the algorithm libraries
# plant_sim (hil::plant) and controller (hil::control) depend on core and Eigen only, never on
# each other; plant_fmu and control_fmu put an FMU behind them (hil::fmi); experiment, the one
# loader, validates the whole experiment for both processes.
add_subdirectory(core)
# FMI 2.0 co-simulation FMUs: the importer (the plant process and the controller use it) and
# the helper that writes one (the rig's cylinder as an FMU, the examples).
add_subdirectory(fmi)
add_subdirectory(shm)
add_subdirectory(daq)
# The wire over the network (optional; its targets are used by daq/dds and the benchmarks).
find_package(CycloneDDS CONFIG QUIET)
add_subdirectory(daq/dds)
add_subdirectory(plant_sim)
add_subdirectory(plant_sim/ehs_cylinder)
add_subdirectory(multi_axis)
add_subdirectory(multi_axis/stewart_fmu)
add_subdirectory(plant_fmu)
add_subdirectory(controller)
add_subdirectory(control_fmu)
add_subdirectory(experiment)
add_subdirectory(recording)
add_subdirectory(rig)
add_subdirectory(tools)
add_subdirectory(plant_process)
add_subdirectory(controller_process)
add_subdirectory(scope)
# Control laws of their own, each a shared library the controller loads (laws/README.md), and
# the CMake package that lets a law outside the tree build against the rig.
add_subdirectory(laws)
# Plants and laws as FMUs of the examples: a single-rod cylinder, a PID law.
add_subdirectory(examples)
include(cmake/install.cmake)

if(HIL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(HIL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HIL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests/bench)
endif()
