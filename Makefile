# sedem — top-level convenience targets. `make demo` and `make test` work on a fresh Debian 12 machine as root.
BUILD ?= build
JOBS ?= $(shell nproc)
PYTHON ?= /usr/bin/python3
DEB_PACKAGES := cmake g++ make git libcli11-dev libtomlplusplus-dev libfmt-dev libgtest-dev libbenchmark-dev \
                nlohmann-json3-dev python3-matplotlib python3-numpy

.PHONY: all deps build demo test test-slow bench reference clean

all: build

# Install the Debian packages that are missing (needs root and the Debian archive).
deps:
	@missing=""; for p in $(DEB_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "sedem: installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: deps $(BUILD)/CMakeCache.txt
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

# Regenerate the scenario reference in README.md from the loader's schema.
reference: build
	$(PYTHON) python/update_reference.py $(BUILD)/sedem README.md

clean:
	rm -rf $(BUILD)
