cmake_minimum_required(VERSION 3.22)
project(sedem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SEDEM_TESTS "Build the test suite" ON)
option(SEDEM_BENCH "Build the benchmarks" OFF)
option(SEDEM_NATIVE "Tune for this CPU (-march=native)" OFF)
option(SEDEM_SANITIZE "Build everything with AddressSanitizer + UBSan at -O1 -g (make test-asan, build-asan/)" OFF)
option(SEDEM_MPI "Distributed runs over MPI (Open MPI from Debian: libopenmpi-dev, openmpi-bin)" OFF)
option(SEDEM_FUZZ "Build only the library and the libFuzzer targets of tests/fuzz (make fuzz, build-fuzz/; clang)" OFF)
option(SEDEM_PYTHON "The Python module sedem._core (pybind11; Debian: pybind11-dev, python3-dev)" OFF)

find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(hwy REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Math (Student's t of the sweep statistics)

# Release: fast, but keep IEEE semantics (no -ffast-math): results must be reproducible bit for bit.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# No contraction of a * b + c into a fused multiply-add: the SIMD contact law (physics/contact/contact_batch.cpp, on
# targets with FMA) must give bitwise the scalar law, and -march=native builds the results of the portable ones.
add_compile_options(-Wall -Wextra -Wpedantic -fno-math-errno -ffp-contract=off)
if(SEDEM_NATIVE)
  add_compile_options(-march=native)
endif()
# Sanitized builds: any UBSan finding aborts (-fno-sanitize-recover) so that it fails the test or the fuzz run.
# -O1 comes after the build type's flags and wins; use CMAKE_BUILD_TYPE=Debug to keep assert() on.
if(SEDEM_SANITIZE OR SEDEM_FUZZ)
  set(SEDEM_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_compile_options(-O1 -g ${SEDEM_SANITIZER_FLAGS})
  add_link_options(${SEDEM_SANITIZER_FLAGS})
endif()
if(SEDEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SEDEM_FUZZ=ON needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage instrumentation of the library; the targets link libFuzzer
endif()
# toml++: the Debian shared library, except in sanitized builds, which compile it header-only into the loader so that
# the parser is instrumented too (ASan checks, libFuzzer coverage), from a copy with known parser bugs patched.
if(SEDEM_SANITIZE OR SEDEM_FUZZ)
  get_target_property(SEDEM_TOML_INCLUDE tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
  include(cmake/toml_patched.cmake)  # sets SEDEM_TOML_PATCHED_INCLUDE
  add_library(sedem_toml_header_only INTERFACE)
  target_include_directories(sedem_toml_header_only SYSTEM INTERFACE ${SEDEM_TOML_PATCHED_INCLUDE})
  target_compile_definitions(sedem_toml_header_only INTERFACE TOML_HEADER_ONLY=1)
  set(SEDEM_TOML sedem_toml_header_only)
else()
  set(SEDEM_TOML tomlplusplus::tomlplusplus)
endif()

# The commit, taken at every build into <build>/generated/sedem_commit.hpp (cmake/commit_stamp.cmake).
set(SEDEM_GENERATED ${CMAKE_BINARY_DIR}/generated)
add_custom_target(sedem_commit_stamp
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${SEDEM_GENERATED}/sedem_commit.hpp
          -P ${CMAKE_SOURCE_DIR}/cmake/commit_stamp.cmake
  BYPRODUCTS ${SEDEM_GENERATED}/sedem_commit.hpp
  COMMENT "" VERBATIM)

file(GLOB_RECURSE SEDEM_LIB_SOURCES CONFIGURE_DEPENDS src/*.cpp)
list(FILTER SEDEM_LIB_SOURCES EXCLUDE REGEX ".*/src/app/main\\.cpp$")
if(NOT SEDEM_MPI)
  list(FILTER SEDEM_LIB_SOURCES EXCLUDE REGEX ".*/src/parallel/ranks/mpi_comm\\.cpp$")
endif()
# The version and compiler only in the files that print them (the commit comes from the generated header), so that
# a new commit recompiles two files rather than the whole library.
set_source_files_properties(src/app/main.cpp src/app/outputs.cpp src/app/sweep.cpp PROPERTIES COMPILE_DEFINITIONS
  "SEDEM_VERSION=\"${PROJECT_VERSION}\";SEDEM_COMPILER=\"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\"")
# The library's settings, shared by sedem_lib and its position-independent twin of the Python module.
function(sedem_configure_library target)
  target_include_directories(${target} PUBLIC src PRIVATE ${SEDEM_GENERATED})
  add_dependencies(${target} sedem_commit_stamp)
  target_link_libraries(${target} PUBLIC OpenMP::OpenMP_CXX fmt::fmt CLI11::CLI11 ${SEDEM_TOML}
                                         nlohmann_json::nlohmann_json HDF5::HDF5 hwy::hwy Boost::headers)
  if(SEDEM_MPI)
    target_link_libraries(${target} PUBLIC MPI::MPI_C)
    # The C API only: no deprecated C++ bindings (Open MPI and MPICH spellings).
    target_compile_definitions(${target} PUBLIC SEDEM_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  endif()
endfunction()
if(SEDEM_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
endif()
add_library(sedem_lib STATIC ${SEDEM_LIB_SOURCES})
sedem_configure_library(sedem_lib)

if(SEDEM_FUZZ)  # the library and the fuzz targets only
  # The fuzz targets are single-threaded. clang (<= 16 at least) rejects lambdas that capture structured bindings
  # when OpenMP is on ("not yet supported in OpenMP"; the scenario loader has them), so the library is compiled without
  # OpenMP here; it still links libomp for omp_set_num_threads and friends.
  set_source_files_properties(${SEDEM_LIB_SOURCES} PROPERTIES COMPILE_OPTIONS "-fno-openmp;-Wno-source-uses-openmp")
  add_subdirectory(tests/fuzz)
  return()
endif()

add_executable(sedem src/app/main.cpp)
target_link_libraries(sedem PRIVATE sedem_lib)
target_include_directories(sedem PRIVATE ${SEDEM_GENERATED})
add_dependencies(sedem sedem_commit_stamp)

# The machine probe that `make bench` runs beside its cases (bench/address_space_probe.cpp): what the threads of one
# process pay on this machine where processes do not.
find_package(Threads REQUIRED)
add_executable(sedem_address_space_probe bench/address_space_probe.cpp)
target_link_libraries(sedem_address_space_probe PRIVATE Threads::Threads)

# The Python module sedem._core (python/bindings/core.cpp, pybind11), beside the package in build/python/sedem. It
# links a position-independent copy of the library, so that the sedem binary keeps its own code generation.
if(SEDEM_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "SEDEM_PYTHON=ON needs pybind11 (Debian: apt-get install pybind11-dev python3-dev), or "
                        "configure with -DSEDEM_PYTHON=OFF")
  endif()
  add_library(sedem_lib_pic STATIC ${SEDEM_LIB_SOURCES})
  sedem_configure_library(sedem_lib_pic)
  set_target_properties(sedem_lib_pic PROPERTIES POSITION_INDEPENDENT_CODE ON)
  pybind11_add_module(sedem_core MODULE python/bindings/core.cpp)
  target_link_libraries(sedem_core PRIVATE sedem_lib_pic)
  set_target_properties(sedem_core PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/sedem)
endif()

if(SEDEM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SEDEM_BENCH)
  add_subdirectory(bench)
endif()

# `sedem plot` and `sedem view` run the scripts copied beside the binary, with the Python package (python/sedem)
# beside them.
configure_file(python/sedem_plot.py ${CMAKE_BINARY_DIR}/python/sedem_plot.py COPYONLY)
configure_file(python/sedem_view.py ${CMAKE_BINARY_DIR}/python/sedem_view.py COPYONLY)
file(GLOB SEDEM_PYTHON_PACKAGE CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/sedem/*.py
     ${PROJECT_SOURCE_DIR}/python/sedem/*.html)
foreach(file ${SEDEM_PYTHON_PACKAGE})
  get_filename_component(name ${file} NAME)
  configure_file(${file} ${CMAKE_BINARY_DIR}/python/sedem/${name} COPYONLY)
endforeach()

# `sedem view` embeds three.js in the page it writes: npm installs the pinned version into the build tree once (at
# configure time: build/npm), and its three.module.min.js and licence are copied into build/python/sedem/vendor/.
# Without npm, or without a registry and with no copy in npm's cache, the build goes on and `sedem view` says what is
# missing. SEDEM_THREE_JS names a three.module.min.js to take instead.
set(SEDEM_THREE_VERSION 0.170.0 CACHE STRING "three.js version that `sedem view` embeds (from npm)")
set(SEDEM_THREE_JS "" CACHE FILEPATH "a three.module.min.js for `sedem view` instead of npm's")
set(SEDEM_THREE_PACKAGE ${CMAKE_BINARY_DIR}/npm/node_modules/three)
if(SEDEM_THREE_JS)
  set(SEDEM_THREE_MODULE ${SEDEM_THREE_JS})
else()
  set(SEDEM_THREE_MODULE ${SEDEM_THREE_PACKAGE}/build/three.module.min.js)
  if(NOT EXISTS ${SEDEM_THREE_MODULE})
    find_program(SEDEM_NPM npm)
    if(SEDEM_NPM)
      message(STATUS "sedem view: npm install three@${SEDEM_THREE_VERSION} into ${CMAKE_BINARY_DIR}/npm")
      execute_process(COMMAND ${SEDEM_NPM} install --prefix ${CMAKE_BINARY_DIR}/npm --no-save --no-audit --no-fund
                              --prefer-offline three@${SEDEM_THREE_VERSION}
                      RESULT_VARIABLE SEDEM_NPM_STATUS OUTPUT_QUIET ERROR_VARIABLE SEDEM_NPM_ERROR TIMEOUT 300)
      if(NOT SEDEM_NPM_STATUS EQUAL 0)
        string(STRIP "${SEDEM_NPM_ERROR}" SEDEM_NPM_ERROR)
        message(WARNING "sedem view: npm could not install three@${SEDEM_THREE_VERSION} (no registry, nor a copy in "
                        "its cache?): `sedem view` will say so. npm: ${SEDEM_NPM_ERROR}")
      endif()
    else()
      message(WARNING "sedem view: npm not found (Debian: apt-get install npm): `sedem view` will need "
                      "--three FILE or -DSEDEM_THREE_JS=FILE")
    endif()
  endif()
endif()
if(EXISTS ${SEDEM_THREE_MODULE})
  configure_file(${SEDEM_THREE_MODULE} ${CMAKE_BINARY_DIR}/python/sedem/vendor/three.module.min.js COPYONLY)
  if(EXISTS ${SEDEM_THREE_PACKAGE}/LICENSE)
    configure_file(${SEDEM_THREE_PACKAGE}/LICENSE ${CMAKE_BINARY_DIR}/python/sedem/vendor/three.LICENSE COPYONLY)
  endif()
endif()
