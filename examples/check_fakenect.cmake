# track_kinect --freenect end to end through Debian's fakenect library (issue 24): a synthetic
# `gestures` run saved with --record-fakenect is replayed by the real libfreenect code path, and
# the replay must track as the synthetic run did; then a dump with a missing file, one with a
# truncated file and a folder without a dump each end with one line and exit code 1, the frames
# before them in the JSON.
# -DEXE=track_kinect -DFAKENECT=/usr/bin/fakenect -DDATA=../shared/data/real -DDIR=scratch folder
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
set(frames 30)
set(gestures palm,fist,gun,approach_1,approach_2,approach_3,grasp_ball,grasp_bottle,pointing)
string(APPEND gestures ,victory,thumbs_up,ok,pinch,count_3,count_4)

# Runs ARGN; it must exit with `code`. Sets `out` and `err` in the caller.
function(run code)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  if(NOT rc EQUAL code)
    message(FATAL_ERROR "${ARGN}: expected exit code ${code}, got ${rc}:\n${o}\n${e}")
  endif()
  set(out "${o}" PARENT_SCOPE)
  set(err "${e}" PARENT_SCOPE)
endfunction()

# The summary's accuracy line: share right [%], median rotation [deg] and translation [mm].
function(accuracy text prefix)
  if(NOT text MATCHES "right in ([0-9.]+)% of frames; hand error median ([0-9.]+) deg / ([0-9.]+) mm")
    message(FATAL_ERROR "no accuracy line in:\n${text}")
  endif()
  set(${prefix}_share ${CMAKE_MATCH_1} PARENT_SCOPE)
  set(${prefix}_deg ${CMAKE_MATCH_2} PARENT_SCOPE)
  set(${prefix}_mm ${CMAKE_MATCH_3} PARENT_SCOPE)
endfunction()

# The hand's template on each line of a JSON lines file, as a list ("none" without a hand).
function(hand_templates file var)
  file(STRINGS ${file} lines)
  set(names)
  foreach(line IN LISTS lines)
    string(JSON n LENGTH "${line}" tracks)
    set(name none)
    if(n GREATER 0)
      math(EXPR last "${n} - 1")
      foreach(t RANGE ${last})
        string(JSON role GET "${line}" tracks ${t} role)
        if(role STREQUAL "hand")
          string(JSON name GET "${line}" tracks ${t} matched_template)
        endif()
      endforeach()
    endif()
    list(APPEND names ${name})
  endforeach()
  set(${var} ${names} PARENT_SCOPE)
endfunction()

set(dump ${DIR}/dump)
run(0 ${EXE} --synthetic gestures --frames ${frames} --quiet --record-fakenect ${dump}
    --json ${DIR}/synthetic.jsonl)
accuracy("${out}" synthetic)
file(STRINGS ${dump}/INDEX.txt index)
list(LENGTH index n)
if(NOT n EQUAL frames)
  message(FATAL_ERROR "${dump}/INDEX.txt: expected ${frames} frames, got ${n}")
endif()

# The replay: the same frames, the same templates on nearly every frame, the same accuracy
# within a frame or two (the raw readings' depth steps are not the synthetic camera's).
run(0 ${FAKENECT} ${dump} ${EXE} --freenect --quiet --gestures ${gestures}
    --json ${DIR}/freenect.jsonl)
if(NOT out MATCHES "fakenect dump [^,]*, ${frames} frames")
  message(FATAL_ERROR "the replay did not read ${frames} frames:\n${out}")
endif()
accuracy("${out}" replay)
hand_templates(${DIR}/synthetic.jsonl a)
hand_templates(${DIR}/freenect.jsonl b)
list(LENGTH b nb)
if(NOT nb EQUAL frames)
  message(FATAL_ERROR "freenect.jsonl: expected ${frames} lines, got ${nb}")
endif()
set(same 0)
foreach(k RANGE 0 29)
  list(GET a ${k} x)
  list(GET b ${k} y)
  if(x STREQUAL y)
    math(EXPR same "${same} + 1")
  endif()
endforeach()
message(STATUS "synthetic ${synthetic_share}% (${synthetic_deg} deg, ${synthetic_mm} mm), "
               "replayed ${replay_share}% (${replay_deg} deg, ${replay_mm} mm), "
               "the same template on ${same} of ${frames} frames")
if(same LESS 27)
  message(FATAL_ERROR "the replay chose the synthetic run's template on only ${same} frames")
endif()
string(REGEX REPLACE "\\..*" "" whole ${synthetic_share})
math(EXPR lo_share "${whole} - 7")  # 2 of 30 frames, in whole percent
if(replay_share LESS lo_share OR replay_mm GREATER 6 OR replay_deg GREATER 6)
  message(FATAL_ERROR "the replay tracks worse than the synthetic run")
endif()

# Bad dumps: one line naming the file, exit 1, the frames before it kept.
foreach(bad missing truncated)
  set(d ${DIR}/${bad})
  file(COPY ${dump}/ DESTINATION ${d})
  list(GET index 9 tenth)
  if(bad STREQUAL "missing")
    file(REMOVE ${d}/${tenth})
    set(what "${tenth}: missing from the dump")
  else()
    file(WRITE ${d}/${tenth} "P5 640 480 65535\n")
    set(what "${tenth}: 17 bytes, a depth frame has 614417 (truncated?)")
  endif()
  run(1 ${FAKENECT} ${d} ${EXE} --freenect --quiet --json ${d}.jsonl)
  string(FIND "${err}" "${what}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${bad} file: expected '${what}' on stderr, got:\n${err}")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -DFILE=${d}.jsonl -DCOUNT=9
                  -P ${CMAKE_CURRENT_LIST_DIR}/check_json_lines.cmake RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${bad} file: the 9 frames before it are not all in the JSON")
  endif()
endforeach()
file(MAKE_DIRECTORY ${DIR}/empty)
run(1 ${FAKENECT} ${DIR}/empty ${EXE} --freenect --quiet)
if(NOT err MATCHES "INDEX.txt: no fakenect dump here")
  message(FATAL_ERROR "a folder without a dump: got\n${err}")
endif()
# A frame fakenect cannot replay (not 640 x 480) is refused with its size.
run(1 ${EXE} --depth-png ${DATA}/asl_kinect_dev/a_depth_0_0030.png --quiet
    --record-fakenect ${DIR}/crop)
if(NOT err MATCHES "fakenect replays 640 x 480 depth images; this frame is 99 x 123")
  message(FATAL_ERROR "a 99 x 123 frame: got\n${err}")
endif()
