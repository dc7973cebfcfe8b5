// throwbench-micro: Google Benchmark micro benchmarks of the model, the integrators, the NLP's
// evaluations, one QP of the custom SQP and full solves (README "Micro benchmarks").
// `throwbench-micro --benchmark_format=csv` prints CSV; --benchmark_filter=REGEX selects.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
