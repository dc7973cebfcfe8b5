# Solvers behind backends/solver.hpp, fed only by the NLP contract backends/nlp.hpp.
file(GLOB THROWBENCH_BACKEND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(throwbench_backends STATIC ${THROWBENCH_BACKEND_SOURCES})
target_include_directories(throwbench_backends PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(throwbench_backends PUBLIC Eigen3::Eigen
  PRIVATE PkgConfig::IPOPT NLopt::nlopt throwbench_suitesparse)
