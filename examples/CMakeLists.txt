add_executable(quickstart quickstart.cpp)
target_link_libraries(quickstart PRIVATE handpose::handpose)
target_compile_options(quickstart PRIVATE ${HANDPOSE_WARNINGS})
