# libFuzzer targets, built only with SEDEM_FUZZ=ON (clang; `make fuzz` configures build-fuzz/). Each file has its own
# LLVMFuzzerTestOneInput and is linked with -fsanitize=fuzzer; the library is compiled with fuzzer-no-link coverage
# and the same address,undefined sanitizers (top-level CMakeLists.txt).
foreach(target fuzz_scenario fuzz_particle_csv)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE sedem_lib)
  target_compile_definitions(${target} PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})  # build-fuzz/fuzz_*
endforeach()
