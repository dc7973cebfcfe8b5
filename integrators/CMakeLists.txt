# RK4 (AD derivatives) and CVODES (forward sensitivities) behind integrators/integrator.hpp.
file(GLOB THROWBENCH_INTEGRATOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(throwbench_integrators STATIC ${THROWBENCH_INTEGRATOR_SOURCES})
target_include_directories(throwbench_integrators PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(throwbench_integrators PUBLIC Eigen3::Eigen
  PRIVATE SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
