# Benchmarks (Google Benchmark): micro/ kernels and whole steps. Built with -DSEDEM_BENCH=ON (`make bench`).
find_package(benchmark REQUIRED)
add_executable(sedem_micro_bench micro/bench_kernels.cpp)
target_link_libraries(sedem_micro_bench PRIVATE sedem_lib benchmark::benchmark)
target_compile_definitions(sedem_micro_bench PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
