# The side-by-side comparison with PCL and Open3D (issue #7). Built with
# -DHANDPOSE_BUILD_COMPARE=ON; each library is optional (Debian's libpcl-dev, libopen3d-dev:
# scripts/deps --with-compare) and skipped with a message when it is not found.

# Debian's PCLConfig.cmake pulls in VTK, whose MPI target needs C and MPI found first.
enable_language(C)
find_package(MPI QUIET COMPONENTS C)
find_package(PCL QUIET COMPONENTS common kdtree search sample_consensus segmentation registration)
# Open3DConfig.cmake declares no compatible-version rule: found without a version.
find_package(Open3D QUIET)
find_package(OpenMP QUIET COMPONENTS CXX)

add_executable(compare compare.cpp)
target_include_directories(compare PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(compare PRIVATE handpose::handpose handpose_examples_io)
target_compile_options(compare PRIVATE ${HANDPOSE_WARNINGS})
target_compile_definitions(compare PRIVATE HANDPOSE_REAL_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/real")

if(PCL_FOUND)
  message(STATUS "handpose compare: PCL ${PCL_VERSION}")
  # PCL's headers are not ours: no warnings from them, and their own definitions.
  add_library(compare_pcl OBJECT compare_pcl.cpp)
  target_include_directories(compare_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(compare_pcl PRIVATE ${PCL_DEFINITIONS} HANDPOSE_COMPARE_PCL)
  target_link_libraries(compare_pcl PRIVATE Eigen3::Eigen)
  # GCC 12 reports -Warray-bounds inside Eigen for PCL's own Umeyama instantiation: theirs, not ours.
  target_compile_options(compare_pcl PRIVATE ${HANDPOSE_WARNINGS} -Wno-array-bounds)
  target_sources(compare PRIVATE $<TARGET_OBJECTS:compare_pcl>)
  target_link_libraries(compare PRIVATE ${PCL_LIBRARIES})
  target_compile_definitions(compare PRIVATE HANDPOSE_COMPARE_PCL)
else()
  message(STATUS "handpose compare: PCL not found (apt-get install libpcl-dev), skipped")
endif()

if(Open3D_FOUND AND OpenMP_CXX_FOUND)
  message(STATUS "handpose compare: Open3D ${Open3D_VERSION}")
  add_library(compare_open3d OBJECT compare_open3d.cpp)
  target_link_libraries(compare_open3d PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
  target_compile_definitions(compare_open3d PRIVATE HANDPOSE_COMPARE_OPEN3D)
  target_compile_options(compare_open3d PRIVATE ${HANDPOSE_WARNINGS})
  target_sources(compare PRIVATE $<TARGET_OBJECTS:compare_open3d>)
  target_link_libraries(compare PRIVATE Open3D::Open3D OpenMP::OpenMP_CXX)
  target_compile_definitions(compare PRIVATE HANDPOSE_COMPARE_OPEN3D)
else()
  message(STATUS "handpose compare: Open3D (or OpenMP) not found (apt-get install libopen3d-dev), skipped")
endif()
