# Test suite: one executable per folder, labelled by its folder (a new folder must be added here, or CMake stops).
#   unit/ -> sedem_unit_tests (label unit); io/, scenario/ -> labels unit plus io / scenario;
#   validation/ (PHYSICS.md §14 checks, label validation); app/ (the sedem binary end to end, label app);
#   mpi/ (label mpi, only with SEDEM_MPI=ON; in `make test`); slow/ (label slow, run by `make test-slow`);
#   fuzz/ holds the libFuzzer targets (own main, built only with SEDEM_FUZZ=ON by `make fuzz`);
#   regression/ holds scripts (compare_outputs.sh), no test executable.
find_package(GTest REQUIRED)
include(GoogleTest)

set(SEDEM_TEST_FOLDERS unit io scenario validation app)
set(SEDEM_TEST_LABELS_unit unit)
set(SEDEM_TEST_LABELS_io unit io)
set(SEDEM_TEST_LABELS_scenario unit scenario)
set(SEDEM_TEST_LABELS_validation validation)
set(SEDEM_TEST_LABELS_app app)
file(GLOB SEDEM_ALL_TEST_SOURCES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
foreach(source ${SEDEM_ALL_TEST_SOURCES})
  get_filename_component(folder ${source} DIRECTORY)
  if(NOT folder IN_LIST SEDEM_TEST_FOLDERS AND NOT folder MATCHES "^(slow|mpi|fuzz)$")
    message(FATAL_ERROR "tests/${source}: the folder tests/${folder} has no test executable and label; add it to "
                        "SEDEM_TEST_FOLDERS in tests/CMakeLists.txt")
  endif()
endforeach()

foreach(folder ${SEDEM_TEST_FOLDERS})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_executable(sedem_${folder}_tests ${sources})
  target_link_libraries(sedem_${folder}_tests PRIVATE sedem_lib GTest::gtest GTest::gtest_main)
  target_compile_definitions(sedem_${folder}_tests PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                           SEDEM_BINARY="$<TARGET_FILE:sedem>")
  add_dependencies(sedem_${folder}_tests sedem)
  gtest_discover_tests(sedem_${folder}_tests PROPERTIES LABELS "${SEDEM_TEST_LABELS_${folder}}" DISCOVERY_TIMEOUT 60)
endforeach()
# The Python package (python/sedem) and examples/python: unittest on the real binary (label app).
add_test(NAME Python.PackageAndQuickstart COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/python/tests)
set_tests_properties(Python.PackageAndQuickstart PROPERTIES LABELS app ENVIRONMENT
  "PYTHONPATH=${PROJECT_SOURCE_DIR}/python;SEDEM_BINARY=$<TARGET_FILE:sedem>;SEDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg;SEDEM_CORE_BUILT=$<IF:$<BOOL:${SEDEM_PYTHON}>,1,0>")
# The sphere renders and the movie (`sedem plot --render`), the browser viewer (`sedem view`, headless Chromium) and
# the H5Part series in ParaView's reader (pvpython): label app. Each says SKIPPED, and ctest counts it skipped, where
# its tool is not installed (ffmpeg only skips the movie's check).
foreach(name render view)
  add_test(NAME Python.${name} COMMAND /usr/bin/python3 -m unittest -v ${name}_test
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(Python.${name} PROPERTIES LABELS app ENVIRONMENT
    "PYTHONPATH=${PROJECT_SOURCE_DIR}/python;SEDEM_BINARY=$<TARGET_FILE:sedem>;SEDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
endforeach()
set_tests_properties(Python.view PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED: chromium not found;SKIPPED: three.js not vendored")
add_test(NAME App.H5PartInParaView COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/app/h5part_paraview.py)
set_tests_properties(App.H5PartInParaView PROPERTIES LABELS app SKIP_RETURN_CODE 77 ENVIRONMENT
  "SEDEM_BINARY=$<TARGET_FILE:sedem>;SEDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
if(SEDEM_PYTHON)
  add_dependencies(sedem_app_tests sedem_core)  # built with the tests (ctest runs what is built)
endif()
# The bench's machine probe runs and reports every case (a few passes: a check that it works, not a measurement).
add_test(NAME Bench.AddressSpaceProbeReports COMMAND $<TARGET_FILE:sedem_address_space_probe> --passes 20)
set_tests_properties(Bench.AddressSpaceProbeReports PROPERTIES LABELS app PASS_REGULAR_EXPRESSION
  "^{\"one_thread_s\": [0-9.]+, \"two_threads_one_region_s\": [0-9.]+, \"two_threads_own_regions_s\": [0-9.]+, \"two_processes_one_region_s\": [0-9.]+, \"core_round_trip_ns\": [0-9.]+")
# The bench script end to end, on one case at 1/50 of its steps.
add_test(NAME Bench.RunBenchQuickWritesTheTable
  COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/bench/run_bench_smoke.sh $<TARGET_FILE:sedem> ${PROJECT_SOURCE_DIR})
set_tests_properties(Bench.RunBenchQuickWritesTheTable PROPERTIES LABELS app)
file(GLOB SEDEM_SLOW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/slow/*.cpp)

if(SEDEM_SLOW_SOURCES)
  add_executable(sedem_slow_tests ${SEDEM_SLOW_SOURCES})
  target_link_libraries(sedem_slow_tests PRIVATE sedem_lib GTest::gtest GTest::gtest_main)
  target_compile_definitions(sedem_slow_tests PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                      SEDEM_BINARY="$<TARGET_FILE:sedem>")
  gtest_discover_tests(sedem_slow_tests PROPERTIES LABELS "slow" DISCOVERY_TIMEOUT 60)
endif()

# tests/mpi/ twice: over threads of one process (`sedem run --ranks N`, label app, every build) and over MPI processes.
file(GLOB SEDEM_MPI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
add_executable(sedem_thread_ranks_tests ${SEDEM_MPI_TEST_SOURCES})
target_link_libraries(sedem_thread_ranks_tests PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(sedem_thread_ranks_tests PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                            SEDEM_BINARY="$<TARGET_FILE:sedem>" SEDEM_RANKS_ON_THREADS=1)
add_dependencies(sedem_thread_ranks_tests sedem)
gtest_discover_tests(sedem_thread_ranks_tests TEST_PREFIX "Threads." PROPERTIES LABELS "app" PROCESSORS 2
                     DISCOVERY_TIMEOUT 60)

if(SEDEM_MPI)
  add_executable(sedem_mpi_tests ${SEDEM_MPI_TEST_SOURCES})
  target_link_libraries(sedem_mpi_tests PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(sedem_mpi_tests PRIVATE SEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     SEDEM_BINARY="$<TARGET_FILE:sedem>"
                                                     SEDEM_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(sedem_mpi_tests sedem)
  # Each case starts up to 4 ranks: it takes both cores of the CI machine.
  gtest_discover_tests(sedem_mpi_tests PROPERTIES LABELS "mpi" PROCESSORS 2 DISCOVERY_TIMEOUT 60)
endif()
