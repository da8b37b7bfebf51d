add_executable(quickstart quickstart.cpp)
target_link_libraries(quickstart PRIVATE handpose::handpose)
target_compile_options(quickstart PRIVATE ${HANDPOSE_WARNINGS})

# Accuracy against the synthetic ground truth (see README, "How good is it").
add_executable(evaluate evaluate.cpp)
target_link_libraries(evaluate PRIVATE handpose::handpose)
target_compile_options(evaluate PRIVATE ${HANDPOSE_WARNINGS})
