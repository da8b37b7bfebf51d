# libFuzzer targets for the examples' loaders (clang only): built with HANDPOSE_BUILD_FUZZERS=ON.
foreach(name png ply pcd gt_log oni)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE Eigen3::Eigen handpose_examples_io)
  target_compile_features(fuzz_${name} PRIVATE cxx_std_20)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
