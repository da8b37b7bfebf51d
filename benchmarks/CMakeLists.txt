find_package(benchmark REQUIRED)

# Shared data generators live with the tests (tests/support/clouds.hpp).
function(handpose_benchmark name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests
                                             ${PROJECT_SOURCE_DIR}/examples)
  target_link_libraries(${name} PRIVATE handpose::handpose handpose_examples_io benchmark::benchmark)
  target_compile_options(${name} PRIVATE ${HANDPOSE_WARNINGS})
endfunction()

handpose_benchmark(icp_bench)
handpose_benchmark(search_bench)
handpose_benchmark(segmentation_bench)
handpose_benchmark(synth_bench)
handpose_benchmark(matching_bench)
handpose_benchmark(fitting_bench)
handpose_benchmark(python_overhead_ref)  # benchmarks/python_overhead.py times it

# Not a timing: the stochastic ICP success rate against the initial angle.
add_executable(stochastic_success stochastic_success.cpp)
target_include_directories(stochastic_success PRIVATE ${PROJECT_SOURCE_DIR}/tests
                                                      ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(stochastic_success PRIVATE handpose::handpose handpose_examples_io)
target_compile_options(stochastic_success PRIVATE ${HANDPOSE_WARNINGS})

# Not timings either: time and memory against input size, and the long run (issue #7).
foreach(tool scaling soak)
  add_executable(${tool} ${tool}.cpp)
  target_include_directories(${tool} PRIVATE ${PROJECT_SOURCE_DIR}/tests
                                             ${PROJECT_SOURCE_DIR}/examples)
  target_link_libraries(${tool} PRIVATE handpose::handpose handpose_examples_io)
  target_compile_options(${tool} PRIVATE ${HANDPOSE_WARNINGS})
endforeach()

# CI builds the benchmarks and smoke-runs them; it never judges their times.
if(HANDPOSE_BUILD_TESTS)
  foreach(b icp_bench search_bench segmentation_bench synth_bench matching_bench fitting_bench)
    add_test(NAME smoke_${b} COMMAND ${b} --benchmark_min_time=0.01)
  endforeach()
  add_test(NAME smoke_stochastic_success COMMAND stochastic_success 2)
  add_test(NAME smoke_scaling COMMAND scaling --quick --reps 1 --out ${CMAKE_CURRENT_BINARY_DIR})
  # The soak's CI version: 300 frames, four cycles of the five sequences; results must repeat
  # a fresh estimator's and memory must stay flat after the first cycle.
  add_test(NAME soak_300_frames COMMAND soak --frames 300 --per-sequence 15 --check)
endif()
