# What the replay tests share (check_fakenect.cmake, check_oni.cmake): a synthetic `gestures`
# run recorded, replayed through a sensor's code path, and the two runs compared.

# Every gesture template: a sensor's run matches palm, gun and fist only unless told.
set(gestures palm,fist,gun,approach_1,approach_2,approach_3,grasp_ball,grasp_bottle,pointing)
string(APPEND gestures ,victory,thumbs_up,ok,pinch,count_3,count_4)

# Runs ARGN; it must exit with `code`. Sets `out` and `err` in the caller.
function(run code)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e
                  TIMEOUT 600)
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

# The replay against the run it recorded: a line per frame in both JSON files, the same hand
# template on all but one frame in ten, the accuracy within two frames in thirty and 6 deg /
# 6 mm (the replay's depths are rounded as the sensor's are). `a` and `b` are the prefixes of
# accuracy() for the recorded run and the replay.
function(compare_replay a_json b_json frames a b)
  hand_templates(${a_json} x)
  hand_templates(${b_json} y)
  list(LENGTH y ny)
  if(NOT ny EQUAL frames)
    message(FATAL_ERROR "${b_json}: expected ${frames} lines, got ${ny}")
  endif()
  set(same 0)
  math(EXPR last "${frames} - 1")
  foreach(k RANGE 0 ${last})
    list(GET x ${k} p)
    list(GET y ${k} q)
    if(p STREQUAL q)
      math(EXPR same "${same} + 1")
    endif()
  endforeach()
  message(STATUS "recorded ${${a}_share}% (${${a}_deg} deg, ${${a}_mm} mm), "
                 "replayed ${${b}_share}% (${${b}_deg} deg, ${${b}_mm} mm), "
                 "the same template on ${same} of ${frames} frames")
  math(EXPR least "${frames} - ${frames} / 10")
  if(same LESS least)
    message(FATAL_ERROR "the replay chose the recorded run's template on only ${same} frames")
  endif()
  string(REGEX REPLACE "\\..*" "" whole ${${a}_share})
  math(EXPR lo_share "${whole} - 7")  # 2 of 30 frames, in whole percent
  if(${b}_share LESS lo_share OR ${b}_mm GREATER 6 OR ${b}_deg GREATER 6)
    message(FATAL_ERROR "the replay tracks worse than the recorded run")
  endif()
endfunction()
