# Benchmarks (Google Benchmark): micro/ kernels and whole steps, and the dt-distribution probe of the multirate
# design. Built with -DSEDEM_BENCH=ON (`make bench`); the whole-run cases are bench/run_bench.py.
find_package(benchmark REQUIRED)
add_executable(sedem_micro_bench micro/bench_kernels.cpp)
target_link_libraries(sedem_micro_bench PRIVATE sedem_lib benchmark::benchmark)
target_compile_definitions(sedem_micro_bench PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Per-particle stable time steps of a run as power-of-two level histograms (docs/design/multirate.md).
add_executable(sedem_dt_distribution dt_distribution.cpp)
target_link_libraries(sedem_dt_distribution PRIVATE sedem_lib)
