# Installs the module the build tree built into a scratch prefix (`cmake --install BUILD
# --component python`, as a user's `cmake --install build` does with the rest) and imports it
# from there with the interpreter it was built for, the prefix's site-packages on the path.
# -DBUILD_DIR=... -DWORK_DIR=... -DPYTHON=/usr/bin/python3
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)  # in the scratch folder: Python imports from the current folder first
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                  WORKING_DIRECTORY ${WORK_DIR})
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --component python --prefix ${prefix})
file(GLOB_RECURSE modules ${prefix}/lib/python3*/dist-packages/handpose*.so)
list(LENGTH modules n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one module under ${prefix}/lib/python3*/dist-packages, got: ${modules}")
endif()
get_filename_component(site ${modules} DIRECTORY)
if(NOT EXISTS ${site}/handpose.pyi)
  message(FATAL_ERROR "the type stub handpose.pyi is not installed beside ${modules}")
endif()
run(${CMAKE_COMMAND} -E env PYTHONPATH=${site} ${PYTHON} -c
    "import handpose, numpy as np\nprint(handpose.__file__)\nr = handpose.estimate_rigid(np.eye(3), np.eye(3) + 1)\nprint(r.status, r.T_target_source[0, 3])")
if(NOT out MATCHES "^${site}/handpose[^\n]*\\.so\nok 1")
  message(FATAL_ERROR "the installed module did not import from ${site}:\n${out}")
endif()
message(STATUS "imported ${modules}")
