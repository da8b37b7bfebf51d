# track_kinect --freenect end to end through Debian's fakenect library (issue 24): a synthetic
# `gestures` run saved with --record-fakenect is replayed by the real libfreenect code path, and
# the replay must track as the synthetic run did; then a dump with a missing file, one with a
# truncated file and a folder without a dump each end with one line and exit code 1, the frames
# before them in the JSON.
# -DEXE=track_kinect -DFAKENECT=/usr/bin/fakenect -DDATA=../shared/data/real -DDIR=scratch folder
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
set(frames 30)

include(${CMAKE_CURRENT_LIST_DIR}/replay_common.cmake)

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
compare_replay(${DIR}/synthetic.jsonl ${DIR}/freenect.jsonl ${frames} synthetic replay)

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
# No Kinect v1 (a CI machine has none; a container may have no USB at all): one line, exit 1.
run(1 ${EXE} --freenect --quiet)
if(NOT err MATCHES "no Kinect v1 found by libfreenect|libfreenect did not start")
  message(FATAL_ERROR "--freenect without a Kinect v1: got\n${err}")
endif()
# A frame fakenect cannot replay (not 640 x 480) is refused with its size.
run(1 ${EXE} --depth-png ${DATA}/asl_kinect_dev/a_depth_0_0030.png --quiet
    --record-fakenect ${DIR}/crop)
if(NOT err MATCHES "fakenect replays 640 x 480 depth images; this frame is 99 x 123")
  message(FATAL_ERROR "a 99 x 123 frame: got\n${err}")
endif()
