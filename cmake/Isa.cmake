# The instruction set every target is compiled for, THROWBENCH_ISA (meta.json's "build" records the outcome):
#   auto       (default) x86-64-v3 (AVX2, FMA, BMI2) when the configuring machine runs code built for it, else
#              the compiler's baseline. The build then runs where it was configured, and on any x86-64-v3 CPU.
#   baseline   the compiler's default target: a binary for any x86-64 CPU.
#   x86-64-v3  always (a machine without it cannot run the build).
#   native     -march=native: the configuring CPU's every extension (also THROWBENCH_NATIVE=ON).
# The results of one build are deterministic; builds for other targets round differently (FMA, vector widths),
# so their iteration counts may differ by one here and there (docs/decisions.md, "The instruction set").
set(THROWBENCH_ISA auto CACHE STRING "Instruction set: auto, baseline, x86-64-v3 or native (README, Build)")
set_property(CACHE THROWBENCH_ISA PROPERTY STRINGS auto baseline x86-64-v3 native)
if(THROWBENCH_NATIVE)
  set(_tb_isa native)
else()
  set(_tb_isa ${THROWBENCH_ISA})
endif()
if(NOT _tb_isa MATCHES "^(auto|baseline|x86-64-v3|native)$")
  message(FATAL_ERROR "THROWBENCH_ISA: must be auto, baseline, x86-64-v3 or native (got '${_tb_isa}')")
endif()

if(_tb_isa STREQUAL "auto")
  # A small program built for x86-64-v3 that must run here and compute an FMA right; a machine without the
  # extensions (or whose system does not enable them) fails it, and the build keeps the baseline.
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
  check_cxx_source_runs([=[
    #include <immintrin.h>
    int main() {
      __builtin_cpu_init();
      if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma") || !__builtin_cpu_supports("bmi2"))
        return 1;
      volatile double a = 1.5, b = 2.0, c = 0.25;
      double out[4];
      _mm256_storeu_pd(out, _mm256_fmadd_pd(_mm256_set1_pd(a), _mm256_set1_pd(b), _mm256_set1_pd(c)));
      return out[3] == 3.25 ? 0 : 1;
    }
  ]=] THROWBENCH_HOST_RUNS_X86_64_V3)
  unset(CMAKE_REQUIRED_FLAGS)
  if(THROWBENCH_HOST_RUNS_X86_64_V3)
    set(_tb_isa x86-64-v3)
  else()
    set(_tb_isa baseline)
  endif()
endif()

if(_tb_isa STREQUAL "x86-64-v3")
  add_compile_options(-march=x86-64-v3)
elseif(_tb_isa STREQUAL "native")
  add_compile_options(-march=native)
endif()
add_compile_definitions(THROWBENCH_ISA_NAME="${_tb_isa}")
message(STATUS "throwbench: instruction set ${_tb_isa} (THROWBENCH_ISA=${THROWBENCH_ISA})")
