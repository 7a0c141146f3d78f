# sedem — top-level convenience targets. `make demo` and `make test` work on a fresh Debian 12 machine as root.
BUILD ?= build
JOBS ?= $(shell nproc)
PYTHON ?= /usr/bin/python3
DEB_PACKAGES := cmake g++ make git libcli11-dev libtomlplusplus-dev libfmt-dev libgtest-dev libbenchmark-dev \
                nlohmann-json3-dev libhdf5-dev libhwy-dev libboost-dev hdf5-tools python3-matplotlib python3-numpy \
                python3-scipy python3-pandas python3-pip python3-setuptools
# `sedem plot --render` (ffmpeg: the movie), `sedem view` (npm: three.js, installed into the build tree when CMake
# configures it) and their tests (headless Chromium draws view.html; xvfb-run gives pvpython a display).
DEB_PACKAGES += ffmpeg chromium xvfb
# npm: installed from Debian only where no `npm` program is on the PATH (a machine may have Node.js from elsewhere,
# whose npm the Debian package would conflict with).
DEB_PACKAGES += $(if $(shell command -v npm 2>/dev/null),,npm)
# ParaView (large: Qt and VTK, ~0.5 GB) for the test that opens snapshots.h5part in its H5Part reader
# (App.H5PartInParaView), so that `make test` on a fresh machine runs it; PARAVIEW=OFF skips the install, and the test
# is then skipped, saying so.
PARAVIEW ?= ON
ifeq ($(PARAVIEW),ON)
DEB_PACKAGES += paraview
endif
# Distributed runs (`mpirun -np N sedem run ...`) and the tests of label mpi: Open MPI. MPI=OFF builds the serial
# program only (CMake's default) and installs neither.
MPI ?= ON
ifeq ($(MPI),ON)
DEB_PACKAGES += libopenmpi-dev openmpi-bin
endif
# The Python module sedem._core (pybind11) beside the package in $(BUILD)/python/sedem; PYTHON_MODULE=OFF skips it.
PYTHON_MODULE ?= ON
ifeq ($(PYTHON_MODULE),ON)
DEB_PACKAGES += pybind11-dev python3-dev
endif
# Only for `make bench`: the competition it runs beside sedem (bench/anchors/), the Debian packages of those of its
# programs that are missing. ANCHORS=OFF runs sedem alone (run_bench.py --no-anchors) and installs none.
ANCHORS ?= ON
BENCH_TOOLS := liggghts:liggghts lmp:lammps mpirun:openmpi-bin /usr/bin/time:time
BENCH_DEB_PACKAGES = $(foreach t,$(BENCH_TOOLS),$(if $(shell command -v $(firstword $(subst :, ,$(t))) 2>/dev/null),,\
                       $(lastword $(subst :, ,$(t)))))
# Only for `make fuzz`: clang with libFuzzer (compiler-rt) and libomp for OpenMP. Debian 12's default clang 14 cannot
# compile src/ (lambdas capturing structured bindings need clang >= 16), so clang 16 from the Debian 12 archive.
FUZZ_CLANG_VERSION ?= 16
FUZZ_DEB_PACKAGES := clang-$(FUZZ_CLANG_VERSION) libclang-rt-$(FUZZ_CLANG_VERSION)-dev libomp-$(FUZZ_CLANG_VERSION)-dev

.PHONY: all deps fuzz-deps bench-deps build demo test test-slow test-asan fuzz bench reference clean

all: build

# $(call apt_install,PACKAGES): install those of the Debian packages that are missing (root or sudo, Debian archive).
define apt_install
	@missing=""; for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "sedem: installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi
endef

deps:
	$(call apt_install,$(DEB_PACKAGES))

fuzz-deps:
	$(call apt_install,$(FUZZ_DEB_PACKAGES))

bench-deps:
ifeq ($(ANCHORS),ON)
	$(call apt_install,$(BENCH_DEB_PACKAGES))
endif

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DSEDEM_MPI=$(MPI) -DSEDEM_PYTHON=$(PYTHON_MODULE) >/dev/null
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	$(BUILD)/sedem run examples/demo.toml --output output/demo --force
	$(BUILD)/sedem plot output/demo
	@echo "sedem demo: results in output/demo (timeseries.csv, particles_final.csv, summary.json)"
	@echo "sedem demo: figures in output/demo/figures/, ParaView series output/demo/snapshots.pvd"

test: build
	cd $(BUILD) && ctest --output-on-failure -LE slow -j $(JOBS)

test-slow: build
	cd $(BUILD) && ctest --output-on-failure -L slow -j $(JOBS)

# The default suite built with AddressSanitizer + UBSan (SEDEM_SANITIZE=ON, -O1 -g, assert() on) in build-asan/.
# Any finding fails its test: UBSan does not recover, ASan halts, leaks count. Not part of `make test` or .ci/run.
ASAN_BUILD ?= build-asan
ASAN_OPTIONS_TEST := halt_on_error=1:detect_leaks=1:print_stacktrace=1:strict_string_checks=1 \
                     check_initialization_order=1:detect_stack_use_after_return=1
SANITIZER_ENV := ASAN_OPTIONS=$(subst $() ,:,$(strip $(ASAN_OPTIONS_TEST))) \
                 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1

$(ASAN_BUILD)/CMakeCache.txt:
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DSEDEM_SANITIZE=ON

test-asan: deps $(ASAN_BUILD)/CMakeCache.txt
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && $(SANITIZER_ENV) ctest --output-on-failure -LE slow -j $(JOBS)

# libFuzzer targets of tests/fuzz/ (SEDEM_FUZZ=ON, clang, address+undefined) in build-fuzz/, each run for
# FUZZ_SECONDS: fuzz_scenario (load_scenario_string; seeds tests/bad_input/, examples/, tests/fuzz/corpus_scenario/,
# dictionary tests/fuzz/scenario.dict) and fuzz_particle_csv (read_particle_csv; seeds tests/fuzz/corpus_csv/).
# Inputs found are kept in build-fuzz/corpus/<target>/; crashes, leaks and timeouts go to
# build-fuzz/artifacts/<target>-*, and the run fails. Reproduce one: build-fuzz/fuzz_scenario build-fuzz/artifacts/FILE
# A finding becomes a corpus test when it is fixed: a new tests/bad_input/NN_name.toml (with its `# expect:` line)
# for input that must be rejected, or a loader/CSV unit test in tests/scenario/ or tests/io/ otherwise.
# Not part of `make test` or .ci/run.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_FLAGS ?= -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
FUZZ_ENV := ASAN_OPTIONS=detect_leaks=1:print_stacktrace=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1

$(FUZZ_BUILD)/CMakeCache.txt:
	CC=clang-$(FUZZ_CLANG_VERSION) CXX=clang++-$(FUZZ_CLANG_VERSION) \
	  cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=Debug -DSEDEM_FUZZ=ON

fuzz: deps fuzz-deps $(FUZZ_BUILD)/CMakeCache.txt
	cmake --build $(FUZZ_BUILD) -j $(JOBS)
	mkdir -p $(FUZZ_BUILD)/artifacts $(FUZZ_BUILD)/corpus/scenario $(FUZZ_BUILD)/corpus/particle_csv
	$(FUZZ_ENV) $(FUZZ_BUILD)/fuzz_scenario -max_total_time=$(FUZZ_SECONDS) $(FUZZ_FLAGS) \
	  -dict=tests/fuzz/scenario.dict -artifact_prefix=$(FUZZ_BUILD)/artifacts/fuzz_scenario- \
	  $(FUZZ_BUILD)/corpus/scenario tests/bad_input examples tests/fuzz/corpus_scenario
	$(FUZZ_ENV) $(FUZZ_BUILD)/fuzz_particle_csv -max_total_time=$(FUZZ_SECONDS) $(FUZZ_FLAGS) \
	  -artifact_prefix=$(FUZZ_BUILD)/artifacts/fuzz_particle_csv- $(FUZZ_BUILD)/corpus/particle_csv tests/fuzz/corpus_csv

# Benchmarks (bench/README.md): Google Benchmark kernels (bench/micro/ -> bench/micro_results.json), then the
# whole-run scenarios of bench/scenarios/ (3 repeats, 1 and 2 threads), with LIGGGHTS and LAMMPS on the same start
# files right beside sedem in every pass (ANCHORS=ON) -> bench/results.csv and bench/results.md, then (MPI=ON) the
# settled and the wide bed on 1 and 2 ranks -> bench/mpi_results.csv.
BENCH_BUILD ?= build-bench
# More run_bench.py options, e.g. BENCH_ARGS=--quick (every case at 1/50 of its steps: a smoke test).
BENCH_ARGS ?=
BENCH_FLAGS = $(if $(filter ON,$(ANCHORS)),,--no-anchors) $(BENCH_ARGS)
bench: deps bench-deps
	cmake -S . -B $(BENCH_BUILD) -DCMAKE_BUILD_TYPE=Release -DSEDEM_BENCH=ON -DSEDEM_TESTS=OFF -DSEDEM_MPI=$(MPI)
	cmake --build $(BENCH_BUILD) -j $(JOBS)
	$(BENCH_BUILD)/bench/sedem_micro_bench --benchmark_min_time=0.5 --benchmark_out=bench/micro_results.json \
	  --benchmark_out_format=json
	$(PYTHON) bench/run_bench.py $(BENCH_BUILD)/sedem --repeats 3 --threads 1,2 --out bench/results.csv $(BENCH_FLAGS)
	if [ "$(MPI)" = ON ]; then $(PYTHON) bench/mpi_bench.py $(BENCH_BUILD)/sedem --repeats 3 --out bench/mpi_results.csv; fi

# Regenerate the scenario reference in README.md from the loader's schema.
reference: build
	$(PYTHON) python/update_reference.py $(BUILD)/sedem README.md

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD)
