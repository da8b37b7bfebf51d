# track_kinect --device through OpenNI2 with no sensor attached (issue 24): Debian's OpenNI2
# ships a DummyDevice driver (URI "Dummy", a 320 x 240 depth pattern without a field of view),
# which runs the live code path end to end: the device, the stream, the intrinsics' fallback,
# the frame loop and --record. A recording of it does not play back (Debian's OniFile player
# spins at start: benchmarks/README.md, "Sensors"), so --oni is not run here.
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
file(SIZE ${DIR}/dummy.oni size)
if(size LESS 1000)
  message(FATAL_ERROR "--record: ${DIR}/dummy.oni holds ${size} bytes")
endif()
execute_process(COMMAND ${EXE} --device NoSuchSensor --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 1 OR NOT err MATCHES "cannot open the depth sensor")
  message(FATAL_ERROR "--device NoSuchSensor: expected exit 1 naming the sensor, got ${rc}:\n${err}")
endif()
