cmake_minimum_required(VERSION 3.21)

# The version has one source: include/handpose/core/version.hpp.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/handpose/core/version.hpp _hp_version_lines
     REGEX "#define HANDPOSE_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(_line IN LISTS _hp_version_lines)
  string(REGEX MATCH "HANDPOSE_VERSION_([A-Z]+) ([0-9]+)" _ ${_line})
  set(_hp_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
endforeach()

project(handpose VERSION ${_hp_MAJOR}.${_hp_MINOR}.${_hp_PATCH} LANGUAGES CXX)

option(HANDPOSE_BUILD_TESTS "Build the unit tests" ${PROJECT_IS_TOP_LEVEL})
option(HANDPOSE_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(HANDPOSE_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" OFF)
option(HANDPOSE_INSTALL "Generate install rules" ${PROJECT_IS_TOP_LEVEL})
option(HANDPOSE_BUILD_COMPARE
       "Build benchmarks/compare (handpose against PCL and Open3D, where found)" OFF)
option(HANDPOSE_BUILD_PYTHON "Build the Python module (pybind11, NumPy)" OFF)
option(HANDPOSE_BUILD_FUZZERS "Build the libFuzzer targets of the examples' loaders (clang)" OFF)

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
if(NOT TARGET nanoflann::nanoflann)
  # Debian 12 ships 1.4.3, whose package reports 1.4.2; >= 1.5 works too.
  find_package(nanoflann 1.4 REQUIRED)
endif()
find_package(Threads REQUIRED)

add_library(handpose INTERFACE)
add_library(handpose::handpose ALIAS handpose)
target_compile_features(handpose INTERFACE cxx_std_20)
include(GNUInstallDirs)
target_include_directories(handpose INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(handpose INTERFACE Eigen3::Eigen nanoflann::nanoflann Threads::Threads)

# Warnings for our own targets only; never for a host project.
set(HANDPOSE_WARNINGS $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)

# The examples' readers and writers (examples/io/: PNG through libpng), for the programs and
# tests that include them; the library itself has no I/O and needs none of this.
if(HANDPOSE_BUILD_TESTS OR HANDPOSE_BUILD_EXAMPLES OR HANDPOSE_BUILD_FUZZERS OR
   HANDPOSE_BUILD_BENCHMARKS OR HANDPOSE_BUILD_COMPARE)
  find_package(PNG REQUIRED)  # Debian: libpng-dev (scripts/deps)
  add_library(handpose_examples_io INTERFACE)
  target_link_libraries(handpose_examples_io INTERFACE PNG::PNG)
endif()

if(HANDPOSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HANDPOSE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(HANDPOSE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HANDPOSE_BUILD_FUZZERS needs clang (CXX=clang++)")
  endif()
  add_subdirectory(tests/fuzz)
endif()
if(HANDPOSE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(HANDPOSE_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(HANDPOSE_BUILD_COMPARE)
  add_subdirectory(benchmarks/compare)
endif()

if(HANDPOSE_INSTALL)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS handpose EXPORT handposeTargets)
  install(EXPORT handposeTargets NAMESPACE handpose::
          DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/handpose)
  configure_package_config_file(cmake/handposeConfig.cmake.in
    ${PROJECT_BINARY_DIR}/handposeConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/handpose)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/handposeConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/handposeConfig.cmake
                ${PROJECT_BINARY_DIR}/handposeConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/handpose)
  install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/handpose)
endif()
