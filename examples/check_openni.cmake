# track_kinect --device through OpenNI2 with no sensor attached (issue 24): Debian's OpenNI2
# ships a DummyDevice driver (URI "Dummy", a 320 x 240 depth pattern without a field of view),
# which runs the live code path end to end: the device, the stream, the intrinsics' fallback,
# the frame loop and --record; the recording then plays back through --oni as it was seen.
# -DEXE=track_kinect -DDIR=scratch folder
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
execute_process(COMMAND ${EXE} --device Dummy --max-frames 5 --record ${DIR}/dummy.oni --quiet
                        --json ${DIR}/dummy.jsonl
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "--device Dummy: exit ${rc}\n${out}\n${err}")
endif()
if(NOT err MATCHES "Dummy reports no field of view; taking a Kinect v1's \\(fx 287.9 px at 320 x 240\\)")
  message(FATAL_ERROR "--device Dummy: no word of the missing field of view:\n${err}")
endif()
if(NOT out MATCHES "summary: Dummy, 5 frames")
  message(FATAL_ERROR "--device Dummy: expected 5 frames:\n${out}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -DFILE=${DIR}/dummy.jsonl -DCOUNT=5
                -P ${CMAKE_CURRENT_LIST_DIR}/check_json_lines.cmake RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "--device Dummy: dummy.jsonl does not hold the 5 frames")
endif()
execute_process(COMMAND ${EXE} --oni ${DIR}/dummy.oni --quiet --json ${DIR}/replay.jsonl
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 0 OR NOT out MATCHES "summary: [^,]*dummy.oni, 5 frames")
  message(FATAL_ERROR "--oni dummy.oni: exit ${rc}, expected 5 frames:\n${out}\n${err}")
endif()
# The recording keeps the field of view it was recorded with: the same hand on every frame.
file(STRINGS ${DIR}/dummy.jsonl seen)
file(STRINGS ${DIR}/replay.jsonl played)
foreach(k RANGE 4)
  list(GET seen ${k} a)
  list(GET played ${k} b)
  string(JSON ta GET "${a}" tracks)
  string(JSON tb GET "${b}" tracks)
  string(JSON na LENGTH "${ta}")
  string(JSON nb LENGTH "${tb}")
  if(NOT na EQUAL nb)
    message(FATAL_ERROR "frame ${k}: ${na} tracks seen live, ${nb} played back")
  endif()
  if(na GREATER 0)
    string(JSON ga GET "${ta}" 0 matched_template)
    string(JSON gb GET "${tb}" 0 matched_template)
    if(NOT ga STREQUAL gb)
      message(FATAL_ERROR "frame ${k}: ${ga} seen live, ${gb} played back")
    endif()
  endif()
endforeach()
execute_process(COMMAND ${EXE} --device NoSuchSensor --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 1 OR NOT err MATCHES "cannot open the depth sensor")
  message(FATAL_ERROR "--device NoSuchSensor: expected exit 1 naming the sensor, got ${rc}:\n${err}")
endif()
