# track_kinect --oni end to end through Debian's OpenNI2 and its OniFile player (issue 24): a
# synthetic `gestures` run saved with --record (io::OniWriter) is played back by OpenNI2, and
# the replay must track as the synthetic run did, with the recording's intrinsics and with
# OpenNI2's own (its field of view, the image's centre); then a recording cut inside a frame,
# one cut after a frame, one OpenNI2's player would drop every frame of, a file that is no
# recording and a missing one each end with one line and exit code 1, the frames before them
# in the JSON.
# -DEXE=track_kinect -DDATA=../shared/data/real -DDIR=scratch folder
cmake_policy(SET CMP0054 NEW)
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
set(frames 30)

include(${CMAKE_CURRENT_LIST_DIR}/replay_common.cmake)

set(oni ${DIR}/gestures.oni)
run(0 ${EXE} --synthetic gestures --frames ${frames} --quiet --record ${oni}
    --json ${DIR}/synthetic.jsonl)
accuracy("${out}" synthetic)
file(STRINGS ${oni}.truth.tsv truths)
list(LENGTH truths n)
if(NOT n EQUAL frames)
  message(FATAL_ERROR "${oni}.truth.tsv: expected ${frames} truths, got ${n}")
endif()

# The replays: the same frames, the same templates on nearly every frame, the same accuracy
# within a frame or two (the depths are whole millimetres in the recording).
set(kinect 575.8,575.8,319.5,239.5)  # the synthetic camera's, which OpenNI2 does not keep
foreach(replay given fov)
  if(replay STREQUAL "given")
    set(k --intrinsics ${kinect})
  else()
    set(k)
  endif()
  run(0 ${EXE} --oni ${oni} ${k} --quiet --gestures ${gestures} --json ${DIR}/${replay}.jsonl)
  if(NOT out MATCHES "summary: [^,]*gestures.oni, ${frames} frames")
    message(FATAL_ERROR "the replay did not read ${frames} frames:\n${out}")
  endif()
  accuracy("${out}" ${replay})
  compare_replay(${DIR}/synthetic.jsonl ${DIR}/${replay}.jsonl ${frames} synthetic ${replay})
endforeach()

# Bad recordings: one line naming the file, exit 1, the frames before it kept. A frame's record
# is its 28-byte header, its 12 bytes of fields and 640 x 480 depths; the file ends with two
# 28-byte records.
file(SIZE ${oni} size)
math(EXPR frame_bytes "28 + 12 + 640 * 480 * 2")
math(EXPR first "${size} - ${frames} * ${frame_bytes} - 56")
math(EXPR eleventh "${first} + 10 * ${frame_bytes}")
math(EXPR cut_inside "${eleventh} + 1000")
math(EXPR cut_after "${eleventh}")
foreach(bad inside after)
  set(f ${DIR}/${bad}.oni)
  file(COPY_FILE ${oni} ${f})
  execute_process(COMMAND truncate -s ${cut_${bad}} ${f} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "truncate -s ${cut_${bad}} ${f} failed")
  endif()
  if(bad STREQUAL "inside")
    set(what "${f}: a depth frame is cut short at byte ${eleventh} after 10 whole frame(s)")
  else()
    set(what "${f}: no end record after 10 whole frame(s) (the recording was not closed?)")
  endif()
  run(1 ${EXE} --oni ${f} --quiet --json ${DIR}/${bad}.jsonl)
  string(FIND "${err}" "${what}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "cut ${bad} a frame: expected '${what}' on stderr, got:\n${err}")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -DFILE=${DIR}/${bad}.jsonl -DCOUNT=10
                  -P ${CMAKE_CURRENT_LIST_DIR}/check_json_lines.cmake RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "cut ${bad} a frame: the 10 frames before it are not all in the JSON")
  endif()
endforeach()

# Without its cropping property (as OpenNI2's Recorder writes its DummyDevice) the player
# drops every frame and waits for ever: refused before it plays.
set(f ${DIR}/no_cropping.oni)
file(COPY_FILE ${oni} ${f})
execute_process(COMMAND perl -0777 -pi -e "s/xnCropping/xnCroppinX/" ${f} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "could not rename the cropping property in ${f}")
endif()
run(1 ${EXE} --oni ${f} --quiet)
if(NOT err MATCHES "no_cropping.oni: no xnCropping property, and OpenNI2's player drops every frame")
  message(FATAL_ERROR "a recording without cropping: got\n${err}")
endif()
file(WRITE ${DIR}/text.oni "not a recording\n")
run(1 ${EXE} --oni ${DIR}/text.oni --quiet)
if(NOT err MATCHES "text.oni: not an OpenNI2 recording \\(no \"NI10\" header\\)")
  message(FATAL_ERROR "a text file: got\n${err}")
endif()
run(1 ${EXE} --oni ${DIR}/missing.oni --quiet)
if(NOT err MATCHES "missing.oni: cannot read")
  message(FATAL_ERROR "a missing file: got\n${err}")
endif()
# A cloud is no depth image: --record refuses it, naming what it is.
run(1 ${EXE} --pcd ${DATA}/pcl_test/bun4.pcd --quiet --record ${DIR}/cloud.oni)
if(NOT err MATCHES "--record: an OpenNI2 recording holds depth images; this frame is a cloud")
  message(FATAL_ERROR "a cloud: got\n${err}")
endif()
