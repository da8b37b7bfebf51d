# The Python module `handpose` (issue 25), built from Debian's pybind11 (pybind11-dev) for
# Debian's interpreter, whose NumPy and pytest scripts/deps installs (python3-numpy,
# python3-pytest); another interpreter with -DPython3_EXECUTABLE=...
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(handpose_python MODULE NO_EXTRAS src/module.cpp src/search.cpp
                    src/registration.cpp src/segmentation.cpp src/depth.cpp src/templates.cpp
                    src/estimator.cpp src/synth.cpp)
set_target_properties(handpose_python PROPERTIES OUTPUT_NAME handpose
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(handpose_python PRIVATE handpose::handpose)
target_compile_options(handpose_python PRIVATE ${HANDPOSE_WARNINGS})
# The type stub beside the module, in the build tree and where it is installed.
configure_file(stubs/handpose.pyi ${CMAKE_BINARY_DIR}/python/handpose.pyi COPYONLY)

if(HANDPOSE_INSTALL)
  # Under the install prefix, where Debian's python3 looks (/usr/local/lib/python3.11/...).
  set(HANDPOSE_PYTHON_INSTALL_DIR
      "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
      CACHE STRING "Where cmake --install puts the Python module, under the prefix")
  install(TARGETS handpose_python LIBRARY DESTINATION ${HANDPOSE_PYTHON_INSTALL_DIR}
          COMPONENT python)
  install(FILES stubs/handpose.pyi DESTINATION ${HANDPOSE_PYTHON_INSTALL_DIR} COMPONENT python)
endif()

if(HANDPOSE_BUILD_TESTS)
  # Installed into a scratch prefix, the module imports from there and works.
  if(HANDPOSE_INSTALL)
    add_test(NAME python_install
             COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
                     -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_check
                     -DPYTHON=${Python3_EXECUTABLE}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/install.cmake)
  endif()
  # The overhead benchmark's smoke run (benchmarks/python_overhead.py; never judged on time).
  if(TARGET python_overhead_ref)
    add_test(NAME smoke_python_overhead
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/benchmarks/python_overhead.py
                     --ref $<TARGET_FILE:python_overhead_ref> --real ${HANDPOSE_REAL_DATA_DIR}
                     --quick)
    set_tests_properties(smoke_python_overhead PROPERTIES
                         ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
  endif()
  # The same calls in C++ (tests/test_against_cpp.py compares), beside the module.
  add_executable(python_reference tests/reference.cpp)
  set_target_properties(python_reference PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                        ${CMAKE_BINARY_DIR}/python)
  target_include_directories(python_reference PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  target_link_libraries(python_reference PRIVATE handpose::handpose handpose_examples_io)
  target_compile_options(python_reference PRIVATE ${HANDPOSE_WARNINGS})
  add_dependencies(handpose_python python_reference)
  # The walkthrough example end to end (its plots only where matplotlib is installed).
  add_test(NAME python_walkthrough
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/examples/walkthrough.py
                   --frames 90 --real ${HANDPOSE_REAL_DATA_DIR}
                   --plots ${CMAKE_CURRENT_BINARY_DIR}/walkthrough_plots)
  set_tests_properties(python_walkthrough PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
    PASS_REGULAR_EXPRESSION "synthetic 'gestures', 90 frames: [0-9]+ right.*NYU frame 1: [^\n]*hand 'palm'")
  # One ctest entry, run alone: its GIL test times two threads against one.
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES RUN_SERIAL TRUE ENVIRONMENT
                       "PYTHONPATH=${CMAKE_BINARY_DIR}/python;HANDPOSE_REAL_DATA_DIR=${HANDPOSE_REAL_DATA_DIR}")
endif()
