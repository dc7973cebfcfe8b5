# Executables: `throwbench` (model, solve, suite, max-range) and `throwbench-micro` (Google Benchmark).
file(GLOB THROWBENCH_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_library(throwbench_cli STATIC ${THROWBENCH_CLI_SOURCES})
target_include_directories(throwbench_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(throwbench_cli PUBLIC throwbench_problem throwbench_integrators throwbench_backends
  CLI11::CLI11 nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)

add_executable(throwbench throwbench_main.cpp)
target_link_libraries(throwbench PRIVATE throwbench_cli)

file(GLOB THROWBENCH_MICRO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro/*.cpp)
if(THROWBENCH_MICRO_SOURCES)
  add_executable(throwbench-micro ${THROWBENCH_MICRO_SOURCES})
  target_link_libraries(throwbench-micro PRIVATE throwbench_cli benchmark::benchmark)
endif()
