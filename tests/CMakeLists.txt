find_package(Catch2 REQUIRED)  # v2 (Debian 12) or v3: both export Catch2::Catch2WithMain
include(Catch)

set(HANDPOSE_REAL_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/real" CACHE PATH
    "Real sensor data (../shared/data/real beside the clone)")

# The files that hold a [threads] test, apart so that the TSan run of .ci/run builds only them.
set(handpose_thread_test_sources
  core/parallel_test.cpp
  search/kdtree_test.cpp
  registration/icp_test.cpp
  registration/stochastic_icp_test.cpp
  segmentation/plane_ransac_test.cpp
  segmentation/remove_planes_test.cpp
  segmentation/clustering_test.cpp
  matching/hand_fit_test.cpp
  matching/matcher_test.cpp)
set(handpose_test_sources
  ${handpose_thread_test_sources}
  core/random_test.cpp
  core/numeric_edges_test.cpp
  cloud/concept_test.cpp
  search/nn_grid_test.cpp
  registration/rigid_test.cpp
  model/hand_model_test.cpp
  fitting/hand_fitter_test.cpp
  synth/hand_test.cpp
  synth/camera_test.cpp
  synth/templates_test.cpp
  matching/geodesic_test.cpp
  matching/real_data_test.cpp
  matching/parts_test.cpp
  golden/golden_trace_test.cpp
  io/io_test.cpp
  examples/failure_test.cpp
  examples/fakenect_test.cpp
  examples/oni_test.cpp)

function(handpose_test_target name)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                             ${PROJECT_SOURCE_DIR}/examples)
  target_link_libraries(${name} PRIVATE handpose::handpose handpose_examples_io Catch2::Catch2WithMain)
  target_compile_definitions(${name} PRIVATE
    HANDPOSE_REAL_DATA_DIR="${HANDPOSE_REAL_DATA_DIR}"
    HANDPOSE_GOLDEN_TRACE="${CMAKE_CURRENT_SOURCE_DIR}/golden/golden_trace.txt"
    HANDPOSE_GOLDEN_REAL="${CMAKE_CURRENT_SOURCE_DIR}/golden/golden_real.txt")
  target_compile_options(${name} PRIVATE ${HANDPOSE_WARNINGS})
endfunction()

add_executable(handpose_tests ${handpose_test_sources})
handpose_test_target(handpose_tests)
add_executable(handpose_thread_tests EXCLUDE_FROM_ALL ${handpose_thread_test_sources})
handpose_test_target(handpose_thread_tests)
catch_discover_tests(handpose_tests)

# The readers' memory, counted by replacing operator new: an executable of its own.
add_executable(handpose_io_memory_tests io/io_memory_test.cpp)
handpose_test_target(handpose_io_memory_tests)
catch_discover_tests(handpose_io_memory_tests)

# Writes the golden traces the tests compare against (tests/golden/record_golden.cpp).
add_executable(handpose_golden_record golden/record_golden.cpp)
target_include_directories(handpose_golden_record PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                          ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(handpose_golden_record PRIVATE handpose::handpose handpose_examples_io)
target_compile_options(handpose_golden_record PRIVATE ${HANDPOSE_WARNINGS})

# Built for this machine's whole instruction set, as many users build, with a plain operator
# new that misaligns for AVX (tests/alignment/misaligned_new.cpp): an over-aligned Eigen value
# kept in storage from plain new faults there at once.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native HANDPOSE_HAS_MARCH_NATIVE)
if(HANDPOSE_HAS_MARCH_NATIVE)
  add_executable(handpose_native_alignment alignment/misaligned_new.cpp)
  target_link_libraries(handpose_native_alignment PRIVATE handpose::handpose handpose_examples_io)
  # GCC 12 takes Eigen's AVX-512 reductions (predux, in avx512fintrin.h) for reads of
  # uninitialised values, a false positive of Eigen's own code outside handpose.
  target_compile_options(handpose_native_alignment PRIVATE ${HANDPOSE_WARNINGS} -march=native
                         $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  add_test(NAME native_alignment COMMAND handpose_native_alignment)
endif()

# Every public header compiles on its own.
file(GLOB_RECURSE public_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/handpose/*.hpp)
set(self_contained_srcs "")
foreach(h IN LISTS public_headers)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/include ${h})
  string(MAKE_C_IDENTIFIER ${rel} id)
  file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/self_contained/${id}.cpp
       CONTENT "#include <${rel}>\n#include <${rel}>\n")
  list(APPEND self_contained_srcs ${CMAKE_CURRENT_BINARY_DIR}/self_contained/${id}.cpp)
endforeach()
add_library(handpose_header_check OBJECT ${self_contained_srcs})
target_link_libraries(handpose_header_check PRIVATE handpose::handpose handpose_examples_io)
target_compile_options(handpose_header_check PRIVATE ${HANDPOSE_WARNINGS})

# A cloud type that does not fit gets a compile error that names the concept.
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
add_test(NAME concept_error_names_point_cloud
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only
          -I${PROJECT_SOURCE_DIR}/include -I${_eigen_inc}
          ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/not_a_cloud.cpp)
set_tests_properties(concept_error_names_point_cloud PROPERTIES
  PASS_REGULAR_EXPRESSION "point_cloud")

# The installed package works in a consumer project (find_package), and add_subdirectory
# builds only the target.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
          -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_check
          -DCXX=${CMAKE_CXX_COMPILER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run.cmake)
