add_executable(quickstart quickstart.cpp)
target_link_libraries(quickstart PRIVATE handpose::handpose handpose_examples_io)
target_compile_options(quickstart PRIVATE ${HANDPOSE_WARNINGS})

# Accuracy against the synthetic ground truth (see README, "How good is it").
add_executable(evaluate evaluate.cpp)
target_link_libraries(evaluate PRIVATE handpose::handpose handpose_examples_io)
target_compile_options(evaluate PRIVATE ${HANDPOSE_WARNINGS})

# Accuracy on labelled real frames (a manifest, e.g. ../shared/data/real/asl_kinect_dev).
add_executable(evaluate_real evaluate_real.cpp)
target_link_libraries(evaluate_real PRIVATE handpose::handpose handpose_examples_io)
target_compile_options(evaluate_real PRIVATE ${HANDPOSE_WARNINGS})

# The program most users meet first (README quick start): a Kinect v1 (libfreenect), OpenNI2
# sensors and recordings, PLY, PCD, depth images or the synthetic scenes. Each sensor library is
# optional: without libfreenect-dev it is built without --freenect, without libopenni2-dev
# without --device / --oni (Debian's OpenNI2 has no Kinect v1 driver).
add_executable(track_kinect track_kinect/main.cpp)
target_include_directories(track_kinect PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(track_kinect PRIVATE handpose::handpose handpose_examples_io)
target_compile_options(track_kinect PRIVATE ${HANDPOSE_WARNINGS})

# Links track_kinect with sensor library NAME when its header and library are found, defining
# HANDPOSE_HAVE_<NAME>; else says which Debian package would bring it.
function(handpose_sensor_library name header suffix library package)
  find_path(HANDPOSE_${name}_INCLUDE_DIR ${header} PATH_SUFFIXES ${suffix})
  find_library(HANDPOSE_${name}_LIBRARY NAMES ${library})
  if(HANDPOSE_${name}_INCLUDE_DIR AND HANDPOSE_${name}_LIBRARY)
    target_include_directories(track_kinect SYSTEM PRIVATE ${HANDPOSE_${name}_INCLUDE_DIR})
    target_link_libraries(track_kinect PRIVATE ${HANDPOSE_${name}_LIBRARY})
    target_compile_definitions(track_kinect PRIVATE HANDPOSE_HAVE_${name}=1)
    message(STATUS "handpose: track_kinect with ${library} (${HANDPOSE_${name}_LIBRARY})")
  else()
    message(STATUS "handpose: track_kinect without ${library} (install ${package})")
  endif()
endfunction()
handpose_sensor_library(OPENNI2 OpenNI.h openni2 OpenNI2 libopenni2-dev)
handpose_sensor_library(FREENECT libfreenect.h libfreenect freenect libfreenect-dev)

if(HANDPOSE_BUILD_TESTS)
  # Smoke runs: the default scene with every output, a real depth image, and bad arguments.
  set(_tk_dir ${CMAKE_CURRENT_BINARY_DIR}/track_kinect_test)
  add_test(NAME track_kinect_synthetic_outputs
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect> -DDIR=${_tk_dir}/ball
                   -DCASE=synthetic -P ${CMAKE_CURRENT_SOURCE_DIR}/check_track_kinect.cmake)
  # The Kinect v1 path through libfreenect, end to end under Debian's fakenect (issue 24).
  find_program(HANDPOSE_FAKENECT fakenect)
  if(HANDPOSE_FREENECT_LIBRARY)
    if(NOT HANDPOSE_FAKENECT)
      set(HANDPOSE_FAKENECT fakenect-not-found-install-libfreenect-bin)  # the test then fails
    endif()
    add_test(NAME track_kinect_fakenect
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect>
                     -DFAKENECT=${HANDPOSE_FAKENECT} -DDATA=${HANDPOSE_REAL_DATA_DIR}
                     -DDIR=${_tk_dir}/fakenect -P ${CMAKE_CURRENT_SOURCE_DIR}/check_fakenect.cmake)
  endif()
  # The report in a browser (scripts/deps --with-browser installs Debian's chromium).
  find_program(HANDPOSE_CHROMIUM NAMES chromium chromium-browser)
  if(NOT HANDPOSE_CHROMIUM)
    set(HANDPOSE_CHROMIUM chromium-not-found-run-scripts-deps-with-browser)  # the test fails
  endif()
  add_test(NAME track_kinect_report_in_browser
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect> -DCHROMIUM=${HANDPOSE_CHROMIUM}
                   -DDIR=${_tk_dir}/browser -P ${CMAKE_CURRENT_SOURCE_DIR}/check_report_browser.cmake)
  if(HANDPOSE_OPENNI2_INCLUDE_DIR AND HANDPOSE_OPENNI2_LIBRARY)
    add_test(NAME track_kinect_openni_dummy
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect> -DDIR=${_tk_dir}/openni
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/check_openni.cmake)
    # A recording played back by OpenNI2's player, end to end (issue 24).
    add_test(NAME track_kinect_oni
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect> -DDATA=${HANDPOSE_REAL_DATA_DIR}
                     -DDIR=${_tk_dir}/oni -P ${CMAKE_CURRENT_SOURCE_DIR}/check_oni.cmake)
  endif()
  add_test(NAME track_kinect_nyu_depth_png
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect> -DDIR=${_tk_dir}/nyu
                   -DCASE=nyu -DDATA=${HANDPOSE_REAL_DATA_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_track_kinect.cmake)
  add_test(NAME track_kinect_pcl_kinect_pcd
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect> -DDIR=${_tk_dir}/pcd
                   -DCASE=pcd -DDATA=${HANDPOSE_REAL_DATA_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_track_kinect.cmake)
  # Real data as the judge (issue 22): the ASL development set with a floor at the level
  # reached (37 of 80 right on 2026-12-18) minus 3 frames, so a regression fails.
  # Floors a few frames under the level reached (benchmarks/README.md, "Real data"): the
  # fitted hand's gesture with the paper's set and with pointing, and the templates' alone.
  add_test(NAME evaluate_real_asl_dev
           COMMAND evaluate_real ${HANDPOSE_REAL_DATA_DIR}/asl_kinect_dev/manifest.tsv
                   --min-right 58 --require-hand
                   --json ${CMAKE_CURRENT_BINARY_DIR}/evaluate_real_asl_dev.json)
  add_test(NAME evaluate_real_asl_dev_pointing
           COMMAND evaluate_real ${HANDPOSE_REAL_DATA_DIR}/asl_kinect_dev/manifest.tsv
                   --gestures palm,fist,gun,pointing --min-right 74 --require-hand)
  add_test(NAME evaluate_real_asl_dev_smaller_hand
           COMMAND evaluate_real ${HANDPOSE_REAL_DATA_DIR}/asl_kinect_dev/manifest.tsv
                   --scale 0.9 --min-right 56 --require-hand)
  add_test(NAME evaluate_real_asl_dev_larger_hand
           COMMAND evaluate_real ${HANDPOSE_REAL_DATA_DIR}/asl_kinect_dev/manifest.tsv
                   --scale 1.1 --min-right 55 --require-hand)
  # How steady the figure is: the set at depth scales 1-2% off (the mean of 76.25 on 2026-12-25,
  # with the hand's samples off the silhouette paying their gaps; benchmarks/README.md, "How
  # steady the ASL figure is").
  add_test(NAME evaluate_real_asl_dev_band
           COMMAND evaluate_real ${HANDPOSE_REAL_DATA_DIR}/asl_kinect_dev/manifest.tsv
                   --gestures palm,fist,gun,pointing --scale 0.98,0.99,1.01,1.02 --min-right 73
                   --require-hand)
  add_test(NAME evaluate_real_asl_dev_templates
           COMMAND evaluate_real ${HANDPOSE_REAL_DATA_DIR}/asl_kinect_dev/manifest.tsv
                   --by template --min-right 34)
  add_test(NAME evaluate_real_missing_manifest
           COMMAND evaluate_real ${CMAKE_CURRENT_BINARY_DIR}/no_such_manifest.tsv)
  set_tests_properties(evaluate_real_missing_manifest PROPERTIES
    PASS_REGULAR_EXPRESSION "no_such_manifest.tsv: cannot read")
  add_test(NAME track_kinect_bad_arguments
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect> -DDIR=${_tk_dir}/bad
                   -DCASE=bad -P ${CMAKE_CURRENT_SOURCE_DIR}/check_track_kinect.cmake)
  # One error path (issue 23): a failure part way keeps the frames before it; write errors.
  add_test(NAME track_kinect_failures
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:track_kinect> -DDIR=${_tk_dir}/failures
                   -DCASE=failures -P ${CMAKE_CURRENT_SOURCE_DIR}/check_track_kinect.cmake)
  add_test(NAME track_kinect_killed
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_track_kinect_kill.sh
                   $<TARGET_FILE:track_kinect> ${_tk_dir}/killed ${CMAKE_COMMAND}
                   ${CMAKE_CURRENT_SOURCE_DIR}/check_json_lines.cmake)
endif()

# Short examples: segmentation of a file, the templates as PLY, ICP of two files.
foreach(name segment_scene make_templates register_pair)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE handpose::handpose handpose_examples_io)
  target_compile_options(${name} PRIVATE ${HANDPOSE_WARNINGS})
endforeach()
if(HANDPOSE_BUILD_TESTS)
  set(_real ${HANDPOSE_REAL_DATA_DIR})
  add_test(NAME example_segment_scene
           COMMAND segment_scene ${_real}/pcl_test/milk_cartoon_all_small_clorox.pcd
                   --out ${CMAKE_CURRENT_BINARY_DIR}/milk_clusters.ply)
  set_tests_properties(example_segment_scene PROPERTIES
                       PASS_REGULAR_EXPRESSION "planes removed.*[0-9]+ clusters")
  add_test(NAME example_make_templates
           COMMAND make_templates ${CMAKE_CURRENT_BINARY_DIR}/templates)
  set_tests_properties(example_make_templates PROPERTIES PASS_REGULAR_EXPRESSION "hand_bottle")
  add_test(NAME example_register_pair
           COMMAND register_pair ${_real}/3dmatch_redkitchen/cloud_bin_1.ply
                   ${_real}/3dmatch_redkitchen/cloud_bin_0.ply
                   --truth ${_real}/3dmatch_redkitchen/gt.log 0 1)
  set_tests_properties(example_register_pair PROPERTIES PASS_REGULAR_EXPRESSION "icp: ok")
  add_test(NAME example_small_programs_bad_input
           COMMAND ${CMAKE_COMMAND} -DSEGMENT=$<TARGET_FILE:segment_scene>
                   -DREGISTER=$<TARGET_FILE:register_pair> -DEVALUATE=$<TARGET_FILE:evaluate>
                   -DEVALUATE_REAL=$<TARGET_FILE:evaluate_real> -DDATA=${_real}
                   -DDIR=${CMAKE_CURRENT_BINARY_DIR}/small_programs_test
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_small_programs.cmake)
endif()
