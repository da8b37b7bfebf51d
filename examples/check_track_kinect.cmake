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
  foreach(args "--bogus" "--ply;${DIR}/missing.ply" "--synthetic;nope" "--depth-encoding;rgb"
          "--frames;many" "--record;x.oni" "--ply;--quiet" "--synthetic;ball;--ply;${DIR}"
          "--oni;${DIR}/missing.oni")
    execute_process(COMMAND ${EXE} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                    ERROR_VARIABLE err)
    if(rc EQUAL 0)
      message(FATAL_ERROR "track_kinect ${args} should fail")
    endif()
    expect_contains("${err}" "track_kinect: ")
    string(REGEX MATCHALL "\n" newlines "${err}")
    list(LENGTH newlines lines)
    if(lines GREATER 1)
      message(FATAL_ERROR "track_kinect ${args}: expected one line of error, got:\n${err}")
    endif()
  endforeach()
  # A broken file: one clear line naming it.
  file(WRITE ${DIR}/broken.ply "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n")
  execute_process(COMMAND ${EXE} --ply ${DIR}/broken.ply RESULT_VARIABLE rc ERROR_VARIABLE err
                  OUTPUT_QUIET)
  if(rc EQUAL 0)
    message(FATAL_ERROR "a broken PLY should fail")
  endif()
  expect_contains("${err}" "broken.ply: header ends early")
endif()
