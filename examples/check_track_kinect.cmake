# Runs track_kinect (EXE) for one CASE and checks what it wrote into DIR.
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})

function(expect_contains text what)
  string(FIND "${text}" "${what}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "expected '${what}' in:\n${text}")
  endif()
endfunction()

# Runs track_kinect with the given arguments; it must succeed. Sets `out` and `err` in the caller.
function(run_ok)
  execute_process(COMMAND ${EXE} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "track_kinect ${ARGN} failed (${rc}):\n${o}\n${e}")
  endif()
  set(out "${o}" PARENT_SCOPE)
  set(err "${e}" PARENT_SCOPE)
endfunction()

# One line on stderr, starting with the program's name.
function(expect_one_error_line what err)
  expect_contains("${err}" "track_kinect: ")
  string(REGEX MATCHALL "\n" newlines "${err}")
  list(LENGTH newlines lines)
  if(NOT lines EQUAL 1)
    message(FATAL_ERROR "track_kinect ${what}: expected one line of error, got:\n${err}")
  endif()
endfunction()

# `file` holds exactly `count` whole JSON lines (check_json_lines.cmake).
function(expect_whole_json_lines file count)
  set(FILE ${file})
  set(COUNT ${count})
  include(${CMAKE_CURRENT_LIST_DIR}/check_json_lines.cmake)
endfunction()

if(CASE STREQUAL "synthetic")
  # No sensor on CI: the default source falls back to the synthetic ball scene.
  run_ok(--frames 12 --json ${DIR}/out.jsonl --report ${DIR}/report)
  expect_contains("${err}" "synthetic 'ball'")
  expect_contains("${out}" "summary: synthetic 'ball'")
  expect_contains("${out}" "object identified on the first frame")
  file(STRINGS ${DIR}/out.jsonl lines)
  list(LENGTH lines n)
  if(NOT n EQUAL 12)
    message(FATAL_ERROR "expected 12 JSON lines, got ${n}")
  endif()
  list(GET lines 0 first)
  foreach(key "\"frame\": 0" "\"state\": \"searching\"" "\"role\": \"object\""
          "\"template\": \"ball\"" "\"T_camera_model\": [" "\"candidates\": [" "\"score\": "
          "\"probability\": " "\"timings_ms\": {\"planes\": " "\"truth\": {\"gesture\": "
          "\"T_camera_hand\": [" "\"touching\": false")
    expect_contains("${first}" "${key}")
  endforeach()
  foreach(f index.html rmse.svg probabilities.svg frame_00000.png frame_00011.png)
    if(NOT EXISTS ${DIR}/report/${f})
      message(FATAL_ERROR "report file ${f} missing")
    endif()
  endforeach()
  file(READ ${DIR}/report/index.html html)
  expect_contains("${html}" "frame_00011.png")
  expect_contains("${html}" "rmse.svg")
elseif(CASE STREQUAL "nyu")
  # The NYU hand frame as a depth image: an open palm.
  run_ok(--depth-png ${DATA}/nyu_hand/depth_1_0000001.png --depth-encoding nyu
         --intrinsics 588.036865,587.075073,320,240 --max-depth 2.0 --no-planes
         --json ${DIR}/nyu.jsonl --quiet)
  file(READ ${DIR}/nyu.jsonl json)
  expect_contains("${json}" "\"source\": \"depth_1_0000001.png\"")
  expect_contains("${json}" "\"role\": \"hand\", \"template\": \"palm\"")
  expect_contains("${out}" "hand templates chosen: palm 1")
  # The fitted hand: its gesture, handedness, scale, finger states and 21 keypoints.
  foreach(key "\"gesture\": \"palm\"" "\"handedness\": " "\"scale\": "
          "\"fingers\": {\"index\": \"extended\"" "\"keypoints\": [[" "\"joint_angles\": ["
          "\"fit\": {\"data_rms\": ")
    expect_contains("${json}" "${key}")
  endforeach()
  string(REGEX MATCH "\"keypoints\": \[[^]]*\]( *, *\[[^]]*\])*\]" kp "${json}")
  string(REGEX MATCHALL "\\[[^][]*\\]" points "${kp}")
  list(LENGTH points n)
  if(NOT n EQUAL 21)
    message(FATAL_ERROR "expected 21 keypoints, got ${n}: ${kp}")
  endif()
elseif(CASE STREQUAL "pcd")
  # PCL's Kinect tabletop frame (a milk carton, no hand): the object templates find it.
  run_ok(--pcd ${DATA}/pcl_test/milk_cartoon_all_small_clorox.pcd --mode auto
         --json ${DIR}/pcd.jsonl --quiet)
  file(READ ${DIR}/pcd.jsonl json)
  expect_contains("${json}" "\"source\": \"milk_cartoon_all_small_clorox.pcd\"")
  expect_contains("${json}" "\"role\": \"object\", \"template\": \"bottle\"")
  expect_contains("${out}" "summary: 1 pcd file(s), 1 frames")
elseif(CASE STREQUAL "bad")
  # A wrong command line: exit 2 and one line, before anything runs.
  foreach(args "--bogus" "--synthetic;nope" "--depth-encoding;rgb" "--frames;many" "--record"
          "--ply;--quiet" "--synthetic;ball;--ply;${DIR}"
          # Numbers out of their domain, not cast or wrapped (issue 23, groups 2, 7, 8).
          "--synthetic;static;--hand-distance;0" "--synthetic;static;--hand-distance;100"
          "--synthetic;static;--hand-distance;-1" "--synthetic;static;--hand-distance;nan"
          "--noise-scale;-1" "--noise-scale;nan" "--seed;-1" "--seed;1e30" "--seed;1.5"
          "--seed;18446744073709551616" "--frames;2.7" "--frames;1e10" "--frames;nan"
          "--threads;5000" "--threads;-1" "--max-frames;-5" "--max-frames;1.5"
          "--depth-png;${DIR};--intrinsics;inf,525,319.5,239.5"
          "--depth-png;${DIR};--intrinsics;525,nan,319.5,239.5"
          "--depth-png;${DIR};--intrinsics;1e-300,525,319.5,239.5"
          "--depth-png;${DIR};--depth-scale;inf" "--depth-png;${DIR};--max-depth;-1"
          "--depth-png;${DIR};--max-depth;0"
          # Options the source would ignore.
          "--ply;${DIR};--depth-scale;0.001" "--ply;${DIR};--max-depth;2"
          "--pcd;${DIR};--hand-distance;1.2" "--synthetic;ball;--skip-bad-files"
          # A name the set has, but not as a gesture.
          "--gestures;ball" "--gestures;nope")
    execute_process(COMMAND ${EXE} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                    ERROR_VARIABLE err)
    if(NOT rc EQUAL 2)
      message(FATAL_ERROR "track_kinect ${args}: expected exit code 2, got ${rc}:\n${err}")
    endif()
    expect_one_error_line("${args}" "${err}")
  endforeach()
  execute_process(COMMAND ${EXE} --gestures ball ERROR_VARIABLE err OUTPUT_QUIET)
  expect_contains("${err}" "--gestures: 'ball' is not a gesture template (gestures: palm, ")
  execute_process(COMMAND ${EXE} --seed 1.5 ERROR_VARIABLE err OUTPUT_QUIET)
  expect_contains("${err}" "--seed needs a whole number, not '1.5'")
  execute_process(COMMAND ${EXE} --seed -1 ERROR_VARIABLE err OUTPUT_QUIET)
  expect_contains("${err}" "--seed must lie within 0-18446744073709551615, not '-1'")
  execute_process(COMMAND ${EXE} --synthetic static --hand-distance 0 ERROR_VARIABLE err
                  OUTPUT_QUIET)
  expect_contains("${err}" "--hand-distance must lie within 0.6 and 3.7, not '0'")
  execute_process(COMMAND ${EXE} --ply ${DIR} --max-depth 2 ERROR_VARIABLE err OUTPUT_QUIET)
  expect_contains("${err}" "--max-depth applies to --depth-png only, not to --ply")
  execute_process(COMMAND ${EXE} --synthetic static --intrinsics 500,500,320,240
                  ERROR_VARIABLE err OUTPUT_QUIET)
  expect_contains("${err}" "--intrinsics applies to --depth-png, --freenect, --oni and --device only, not to --synthetic")
  execute_process(COMMAND ${EXE} --freenect 64 ERROR_VARIABLE err OUTPUT_QUIET)
  expect_contains("${err}" "--freenect must lie within 0-63, not '64'")
  # A seed past 2^53 is taken whole, not through a double.
  run_ok(--synthetic static --frames 1 --seed 9007199254740993 --quiet)
  expect_contains("${out}" "(seed 9007199254740993)")
  # An input that cannot be read: exit 1 and one line.
  foreach(args "--ply;${DIR}/missing.ply" "--oni;${DIR}/missing.oni" "--pcd;${DIR}")
    execute_process(COMMAND ${EXE} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                    ERROR_VARIABLE err)
    if(NOT rc EQUAL 1)
      message(FATAL_ERROR "track_kinect ${args}: expected exit code 1, got ${rc}:\n${err}")
    endif()
    expect_one_error_line("${args}" "${err}")
  endforeach()
  # A broken file: one clear line naming it.
  file(WRITE ${DIR}/broken.ply "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n")
  execute_process(COMMAND ${EXE} --ply ${DIR}/broken.ply RESULT_VARIABLE rc ERROR_VARIABLE err
                  OUTPUT_QUIET)
  if(NOT rc EQUAL 1)
    message(FATAL_ERROR "a broken PLY should fail with exit code 1, got ${rc}")
  endif()
  expect_contains("${err}" "broken.ply: header ends early")
elseif(CASE STREQUAL "failures")
  # Issue 23, group 1: a failure part way loses none of the frames before it.
  # Four small PLY frames (a plane of points at 1.5 m), the third truncated.
  set(header "ply\nformat ascii 1.0\nelement vertex 400\nproperty float x\nproperty float y\n")
  string(APPEND header "property float z\nend_header\n")
  set(body "")
  foreach(i RANGE 0 399)
    math(EXPR u "${i} % 20 - 10")
    math(EXPR v "${i} / 20 - 10")
    string(APPEND body "0.0${u} 0.0${v} 1.5\n")
  endforeach()
  string(REPLACE "0.0-" "-0.0" body "${body}")
  foreach(name a b d)
    file(WRITE ${DIR}/frames/${name}.ply "${header}${body}")
  endforeach()
  file(WRITE ${DIR}/frames/c.ply "${header}0.01 0.02 1.5\n0.03")
  execute_process(COMMAND ${EXE} --ply ${DIR}/frames --json ${DIR}/stop.jsonl
                  --report ${DIR}/stop_report --quiet
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 1)
    message(FATAL_ERROR "a bad third file should end the run with exit code 1, got ${rc}:\n${err}")
  endif()
  expect_one_error_line("bad third file" "${err}")
  expect_contains("${err}" "c.ply: ")
  expect_contains("${out}" "summary: 4 ply file(s), 2 frames")
  expect_whole_json_lines(${DIR}/stop.jsonl 2)
  foreach(f index.html rmse.svg probabilities.svg frame_00000.png)
    if(NOT EXISTS ${DIR}/stop_report/${f})
      message(FATAL_ERROR "the report of the frames before the bad file lacks ${f}")
    endif()
  endforeach()
  # --skip-bad-files names it, counts it and goes on.
  run_ok(--ply ${DIR}/frames --json ${DIR}/skip.jsonl --skip-bad-files --quiet)
  expect_contains("${err}" "track_kinect: skipped ${DIR}/frames/c.ply: ")
  expect_contains("${out}" "summary: 4 ply file(s), 3 frames")
  expect_contains("${out}" "skipped 1 bad file(s)")
  expect_whole_json_lines(${DIR}/skip.jsonl 3)
  # A full disk is a write error, not a silent success.
  execute_process(COMMAND ${EXE} --synthetic static --frames 2 --json /dev/full --quiet
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(NOT rc EQUAL 1)
    message(FATAL_ERROR "--json /dev/full should fail with exit code 1, got ${rc}")
  endif()
  expect_contains("${err}" "/dev/full: cannot write (No space left on device)")
  # A snapshot that cannot be written (a folder in its place) ends the run with its name; the
  # JSON line of that frame and the report's page are still written.
  file(MAKE_DIRECTORY ${DIR}/blocked/frame_00000.png)
  execute_process(COMMAND ${EXE} --synthetic static --frames 4 --json ${DIR}/blocked.jsonl
                  --report ${DIR}/blocked --quiet
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(NOT rc EQUAL 1)
    message(FATAL_ERROR "an unwritable snapshot should fail with exit code 1, got ${rc}:\n${err}")
  endif()
  expect_one_error_line("unwritable snapshot" "${err}")
  expect_contains("${err}" "frame_00000.png: cannot write")
  expect_whole_json_lines(${DIR}/blocked.jsonl 1)
  if(NOT EXISTS ${DIR}/blocked/index.html)
    message(FATAL_ERROR "the report's page should be written after a snapshot failed")
  endif()
endif()
