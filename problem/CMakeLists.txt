# Immutable definitions: robot, model (header-only templates), OCP, transcription, scenarios.
file(GLOB THROWBENCH_PROBLEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(throwbench_problem STATIC ${THROWBENCH_PROBLEM_SOURCES})
target_include_directories(throwbench_problem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(throwbench_problem PUBLIC Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus)
