# Test suite. Every tests/**/*.cpp except tests/slow/, tests/mpi/ and tests/fuzz/ goes into sedem_tests (labels unit,
# validation, app); tests/mpi/*.cpp goes into sedem_mpi_tests (label mpi, only with SEDEM_MPI=ON; in `make test`);
# tests/slow/*.cpp goes into sedem_slow_tests (label slow, run by `make test-slow`); tests/fuzz/ holds the libFuzzer
# targets (own main, built only with SEDEM_FUZZ=ON by `make fuzz`).
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB_RECURSE SEDEM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER SEDEM_TEST_SOURCES EXCLUDE REGEX ".*/tests/(slow|fuzz|mpi)/.*")
file(GLOB SEDEM_SLOW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/slow/*.cpp)

add_executable(sedem_tests ${SEDEM_TEST_SOURCES})
target_link_libraries(sedem_tests PRIVATE sedem_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(sedem_tests PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               SEDEM_BINARY="$<TARGET_FILE:sedem>")
add_dependencies(sedem_tests sedem)
# Labels by suite: validation (PHYSICS.md §14 checks), app (the sedem binary end to end), unit (the rest).
set(SEDEM_VALIDATION_SUITES "Validation.*:Dynamics.*:Static.*:Piston.*:Studies.*")
set(SEDEM_APP_SUITES "Cli.*:Resume.*:Faults.*:BadInputCli.*:Readme.*:Sweep.*")
gtest_discover_tests(sedem_tests TEST_FILTER "${SEDEM_VALIDATION_SUITES}" PROPERTIES LABELS "validation"
                     DISCOVERY_TIMEOUT 60)
gtest_discover_tests(sedem_tests TEST_FILTER "${SEDEM_APP_SUITES}" PROPERTIES LABELS "app" DISCOVERY_TIMEOUT 60)
gtest_discover_tests(sedem_tests TEST_FILTER "-${SEDEM_VALIDATION_SUITES}:${SEDEM_APP_SUITES}" PROPERTIES LABELS "unit"
                     DISCOVERY_TIMEOUT 60)

if(SEDEM_SLOW_SOURCES)
  add_executable(sedem_slow_tests ${SEDEM_SLOW_SOURCES})
  target_link_libraries(sedem_slow_tests PRIVATE sedem_lib GTest::gtest GTest::gtest_main)
  target_compile_definitions(sedem_slow_tests PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                      SEDEM_BINARY="$<TARGET_FILE:sedem>")
  gtest_discover_tests(sedem_slow_tests PROPERTIES LABELS "slow" DISCOVERY_TIMEOUT 60)
endif()

if(SEDEM_MPI)
  file(GLOB SEDEM_MPI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
  add_executable(sedem_mpi_tests ${SEDEM_MPI_TEST_SOURCES})
  target_link_libraries(sedem_mpi_tests PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(sedem_mpi_tests PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     SEDEM_BINARY="$<TARGET_FILE:sedem>"
                                                     SEDEM_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(sedem_mpi_tests sedem)
  # Each case starts up to 4 ranks: it takes both cores of the CI machine.
  gtest_discover_tests(sedem_mpi_tests PROPERTIES LABELS "mpi" PROCESSORS 2 DISCOVERY_TIMEOUT 60)
endif()
