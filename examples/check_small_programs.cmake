# segment_scene, register_pair, evaluate and evaluate_real on bad command lines and bad files
# (issue 23, groups 8 and 10): each must end with its documented exit code and a line naming
# what is wrong; and evaluate_real's JSON for one frame holds the fit's residuals.
# -DSEGMENT=... -DREGISTER=... -DEVALUATE=... -DEVALUATE_REAL=...
# -DDATA=../shared/data/real -DDIR=scratch folder
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
set(kitchen ${DATA}/3dmatch_redkitchen)

# Runs the command in ARGN; it must exit with `code` and print `what` on stderr, and nothing on
# stdout (no work was done) when `quiet` is TRUE.
function(expect_exit code what quiet)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL code)
    message(FATAL_ERROR "${ARGN}: expected exit code ${code}, got ${rc}:\n${out}\n${err}")
  endif()
  string(FIND "${err}" "${what}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${ARGN}: expected '${what}' on stderr, got:\n${err}")
  endif()
  if(quiet AND NOT out STREQUAL "")
    message(FATAL_ERROR "${ARGN}: should stop before any work, printed:\n${out}")
  endif()
endfunction()

set(cloud ${DATA}/pcl_test/milk_cartoon_all_small_clorox.pcd)
expect_exit(2 "missing value after --out" TRUE ${SEGMENT} ${cloud} --out)
expect_exit(2 "--eps needs a number, not 'abc'" TRUE ${SEGMENT} ${cloud} --eps abc)
expect_exit(2 "--min-points must lie within 1-1000000, not '-1'" TRUE
            ${SEGMENT} ${cloud} --min-points -1)
expect_exit(2 "--threshold must lie within" TRUE ${SEGMENT} ${cloud} --threshold nan)
expect_exit(2 "unknown option --bogus" TRUE ${SEGMENT} ${cloud} --bogus 1)
expect_exit(1 "no_such.pcd" TRUE ${SEGMENT} ${DIR}/no_such.pcd)

set(pair ${kitchen}/cloud_bin_1.ply ${kitchen}/cloud_bin_0.ply)
expect_exit(2 "--voxel must lie within" TRUE ${REGISTER} ${pair} --voxel nan)
expect_exit(2 "--voxel must lie within" TRUE ${REGISTER} ${pair} --voxel -1)
expect_exit(2 "--perturb needs DEG,CM, not 'abc'" TRUE ${REGISTER} ${pair} --perturb abc)
expect_exit(2 "--perturb CM needs a number, not 'x'" TRUE ${REGISTER} ${pair} --perturb 5,x)
expect_exit(2 "--iterations must lie within 1-10000" TRUE ${REGISTER} ${pair} --iterations 0)
expect_exit(2 "--truth J needs a whole number" TRUE ${REGISTER} ${pair} --truth gt.log 0 1.5)
# A gt.log with a value that is no number names its line.
file(WRITE ${DIR}/gt.log "0 1 60\n1 0 0 0\n0 nan 0 0\n0 0 1 0\n0 0 0 1\n")
expect_exit(1 "gt.log: line 3: expected a finite number, not 'nan'" TRUE
            ${REGISTER} ${pair} --truth ${DIR}/gt.log 0 1)
file(WRITE ${DIR}/short.log "0 1 60\n1 0 0 0\n0 1 0 0\n")
expect_exit(1 "short.log: line 3: the file ends inside a matrix" TRUE
            ${REGISTER} ${pair} --truth ${DIR}/short.log 0 1)
# ICP that fails (two points are too few) exits 3 with its Status, not 0.
file(WRITE ${DIR}/two.ply
     "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
     "property float z\nend_header\n0 0 1\n0.1 0 1\n")
expect_exit(3 "icp failed" FALSE ${REGISTER} ${DIR}/two.ply ${kitchen}/cloud_bin_0.ply)
execute_process(COMMAND ${REGISTER} ${DIR}/two.ply ${kitchen}/cloud_bin_0.ply
                OUTPUT_VARIABLE out ERROR_QUIET)
string(FIND "${out}" "icp: too_few_points" at)
if(at EQUAL -1)
  message(FATAL_ERROR "register_pair should print ICP's Status, printed:\n${out}")
endif()
# evaluate and evaluate_real read their numbers the same way.
set(manifest ${DATA}/asl_kinect_dev/manifest.tsv)
expect_exit(2 "--seed needs a whole number, not '1.5'" TRUE ${EVALUATE_REAL} ${manifest} --seed 1.5)
expect_exit(2 "--scale must lie within 0.5 and 2, not 'nan'" TRUE
            ${EVALUATE_REAL} ${manifest} --scale nan)
expect_exit(2 "--scale needs a number, not 'abc'" TRUE ${EVALUATE_REAL} ${manifest} --scale 0.9,abc)
expect_exit(2 "--scale needs a number, not ''" TRUE ${EVALUATE_REAL} ${manifest} --scale 0.9,)
expect_exit(2 "--scale must lie within 0.5 and 2, not '3'" TRUE
            ${EVALUATE_REAL} ${manifest} --scale 1,3)
expect_exit(2 "--threads must lie within 0-256, not '-1'" TRUE
            ${EVALUATE_REAL} ${manifest} --threads -1)
# One frame's JSON: the fitted hand's residuals beside its gesture.
file(STRINGS ${manifest} lines)
list(GET lines 0 header)
list(GET lines 1 first)
string(REGEX MATCH "^[^\t]+" png "${first}")
file(COPY ${DATA}/asl_kinect_dev/${png} DESTINATION ${DIR})
file(WRITE ${DIR}/one.tsv "${header}\n${first}\n")
execute_process(COMMAND ${EVALUATE_REAL} ${DIR}/one.tsv --json ${DIR}/one.json
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "evaluate_real on one frame: exit code ${rc}:\n${err}")
endif()
file(READ ${DIR}/one.json json)
foreach(key fit_rms_mm model_rms_mm inlier_share coverage arm_coverage)
  if(NOT json MATCHES "\"${key}\": [0-9]")
    message(FATAL_ERROR "evaluate_real --json: no number for ${key} in:\n${json}")
  endif()
endforeach()
expect_exit(2 "--population must lie within 1-1000, not '0'" FALSE ${EVALUATE} --population 0)
expect_exit(2 "--hand-distance needs a number, not 'far'" FALSE ${EVALUATE} --hand-distance far)
expect_exit(2 "--seed must lie within" FALSE ${EVALUATE} --seed -1)
message(STATUS "segment_scene, register_pair, evaluate and evaluate_real refuse what they should")
