# The report as a person sees it (issue 24): index.html of a short synthetic run opened in
# headless Chromium must load without console errors, and its screenshot must not be blank.
# The screenshot stays at DIR/report.png (CI prints the path).
# -DEXE=track_kinect -DCHROMIUM=/usr/bin/chromium -DDIR=scratch folder
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
execute_process(COMMAND ${EXE} --synthetic gestures --frames 40 --quiet --report ${DIR}/report
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "track_kinect --report: exit ${rc}\n${out}\n${err}")
endif()
foreach(f index.html timeline.svg probabilities.svg rmse.svg frame_00000.png frame_00000_full.png)
  if(NOT EXISTS ${DIR}/report/${f})
    message(FATAL_ERROR "the report has no ${f}")
  endif()
endforeach()
# Every picture the page shows is there (a browser shows a missing one without a word).
file(READ ${DIR}/report/index.html html)
string(REGEX MATCHALL "src=\"[^\"]+\"" sources "${html}")
foreach(src IN LISTS sources)
  string(REGEX REPLACE "src=\"([^\"]+)\"" "\\1" f "${src}")
  if(NOT EXISTS ${DIR}/report/${f})
    message(FATAL_ERROR "index.html shows ${f}, which the report does not have")
  endif()
endforeach()
execute_process(COMMAND ${CHROMIUM} --headless --no-sandbox --disable-gpu --hide-scrollbars
                        --enable-logging=stderr --v=0 --window-size=1400,1600
                        --screenshot=${DIR}/report.png file://${DIR}/report/index.html
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${CHROMIUM}: exit ${rc}\n${err}")
endif()
# Console messages come as "CONSOLE(line)" or ":CONSOLE:" on stderr; a page that fails to load
# an image says so too.
string(REGEX MATCHALL "[^\n]*(CONSOLE|Failed to load|net::ERR_)[^\n]*" console "${err}")
if(console)
  message(FATAL_ERROR "index.html: the browser reported\n${console}")
endif()
file(SIZE ${DIR}/report.png size)
# A blank 1400 x 1600 page compresses to a few kB; the plots and snapshots to over 100 kB.
if(size LESS 40000)
  message(FATAL_ERROR "${DIR}/report.png is ${size} bytes: a blank page?")
endif()
message(STATUS "report screenshot: ${DIR}/report.png (${size} bytes)")
