# psdtrace: `make demo` and `make test` on a fresh Debian machine. Each target installs
# what is missing (Debian packages only when absent, a .venv, Python deps), then builds.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
BUILD := build
APT_PACKAGES := libeigen3-dev libceres-dev libgtest-dev
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
# Built here to run here: this machine's vector units (a wheel for elsewhere: NATIVE=OFF).
NATIVE ?= ON
BUILD_DEPS := "scikit-build-core>=0.10" "pybind11>=2.12" ninja cmake
CPP_SOURCES := $(shell find cpp python/bindings tests/cpp tests/device -name '*.cpp' -o -name '*.hpp' -o -name '*.c' -o -name '*.h' -o -name CMakeLists.txt 2>/dev/null)
PY_SOURCES := $(shell find python/psdtrace examples -name '*.py' -o -name '*.pyi' -o -name '*.toml' 2>/dev/null)

.PHONY: all setup system-deps install demo test test-fast ctest pytest pytest-fast lint check-sanitizers sanitizer-tree sanitizer-run bench stubs docs clean
all: test

system-deps:
	@missing=""; for pkg in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${db:Status-Status}' $$pkg 2>/dev/null | grep -qx installed || missing="$$missing $$pkg"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "[setup] installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends$$missing >/dev/null; \
	fi

$(VENV)/.stamp-deps: pyproject.toml | system-deps
	@echo "[setup] Python environment in $(VENV)"
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@$(PIP) install -q --disable-pip-version-check --upgrade pip
	@$(PIP) install -q --disable-pip-version-check $(BUILD_DEPS)
	@$(PY) -c 'import tomllib, subprocess, sys; p = tomllib.load(open("pyproject.toml", "rb"))["project"]; \
	  deps = p["dependencies"] + p["optional-dependencies"]["test"]; \
	  subprocess.check_call([sys.executable, "-m", "pip", "install", "-q", "--disable-pip-version-check", *deps])'
	@touch $@

# The package, installed (not editable) from a kept build directory: incremental rebuilds. ctest
# builds its tests in the same Release tree ($(BUILD)/cpp), so the core is compiled once for the
# extension and the C++ tests (`make demo` builds no test).
$(VENV)/.stamp-install: $(VENV)/.stamp-deps $(CPP_SOURCES) $(PY_SOURCES) pyproject.toml
	@echo "[build] psdtrace (C++ core + extension)"
	@$(PIP) install -q --disable-pip-version-check --no-build-isolation --no-deps \
	  -Cbuild-dir=$(BUILD)/cpp -Ccmake.define.PSDTRACE_NATIVE=$(NATIVE) .
	@touch $@

setup: $(VENV)/.stamp-deps
install: $(VENV)/.stamp-install

ctest: $(VENV)/.stamp-install
	@echo "[ctest] C++ tests"
	@$(VENV)/bin/cmake -S . -B $(BUILD)/cpp -DPSDTRACE_BUILD_TESTS=ON -DPSDTRACE_TEST_PYTHON=$(abspath $(PY)) >/dev/null
	@$(VENV)/bin/cmake --build $(BUILD)/cpp -j $(JOBS)
	@cd $(BUILD)/cpp && ../../$(VENV)/bin/ctest --output-on-failure -j $(JOBS)

pytest: $(VENV)/.stamp-install
	@echo "[pytest] Python tests"
	@$(PY) -m pytest -q

# Everything CI runs: the C++ tests (and again under the sanitizers), the Python tests, ruff + mypy.
# (Building the sanitized tree at nice 19 beside pytest, which keeps one core busy, was tried: a
# timing test of the emulator failed once on the loaded machine, so the steps stay in sequence.)
test: ctest check-sanitizers pytest lint

# The quick loop while developing: the C++ tests and every Python test not marked slow.
pytest-fast: $(VENV)/.stamp-install
	@echo "[pytest] Python tests (not slow)"
	@$(PY) -m pytest -q -m "not slow"
test-fast: ctest pytest-fast

# Static checks of the Python package (configured in pyproject.toml).
lint: $(VENV)/.stamp-deps
	@echo "[lint] ruff + mypy"
	@$(VENV)/bin/ruff check python/psdtrace tests/python
	@$(VENV)/bin/mypy

# The C++ tests again, built with AddressSanitizer + UndefinedBehaviorSanitizer (any report fails):
# its own tree (CMake option PSDTRACE_SANITIZE: the core and tests/cpp only, no extension, no
# device library) at -O1, the level ASan's documentation asks for a usable speed (-O0 for the
# Ceres fits: cpp/CMakeLists.txt).
SANITIZER_ENV := ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
sanitizer-tree: $(VENV)/.stamp-deps
	@$(VENV)/bin/cmake -S . -B $(BUILD)/asan -G Ninja -DCMAKE_BUILD_TYPE=None "-DCMAKE_CXX_FLAGS=-O1" \
	  -DCMAKE_MAKE_PROGRAM=$(abspath $(VENV)/bin/ninja) -DPSDTRACE_BUILD_TESTS=ON -DPSDTRACE_NATIVE=OFF \
	  -DPSDTRACE_SANITIZE=ON >/dev/null
	@$(VENV)/bin/cmake --build $(BUILD)/asan -j $(JOBS)
sanitizer-run:
	@echo "[sanitizers] C++ tests under ASan + UBSan"
	@cd $(BUILD)/asan && $(SANITIZER_ENV) ../../$(VENV)/bin/ctest --output-on-failure -j $(JOBS)
check-sanitizers: sanitizer-tree
	@$(MAKE) --no-print-directory sanitizer-run

demo: $(VENV)/.stamp-install
	@$(VENV)/bin/psdtrace demo

# The documentation site (mkdocs-material, mkdocs.yml): site/. The strict build fails on a broken link.
docs: $(VENV)/.stamp-install
	@NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet
	@echo "[docs] site/index.html"

bench: $(VENV)/.stamp-install
	@$(VENV)/bin/psdtrace bench --json bench.json

# Regenerate the committed type stubs of the extension after changing a binding.
stubs: $(VENV)/.stamp-install
	@$(PIP) install -q --disable-pip-version-check pybind11-stubgen
	@$(VENV)/bin/pybind11-stubgen psdtrace._core -o build/stubs --ignore-invalid-expressions ".*object at 0x.*" >/dev/null 2>&1
	@cp build/stubs/psdtrace/_core.pyi python/psdtrace/_core.pyi
	@echo "[stubs] python/psdtrace/_core.pyi"

clean:
	rm -rf $(BUILD) $(VENV) demo-output bench.json site
