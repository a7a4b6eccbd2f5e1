# helitrack: two set-up commands on a fresh Debian machine, `make demo` and `make test`.
# Every target installs what is missing first (scripts/install-deps.sh, idempotent).

BUILD_DIR      ?= build
SANITIZE_DIR   ?= build-sanitize
BUILD_TYPE     ?= Release
JOBS           ?= $(shell nproc)
WERROR         ?= $(if $(CI),ON,OFF)
# Debian's python3-matplotlib installs into the system interpreter, which need not be the first python3 on PATH.
PYTHON         ?= /usr/bin/python3
RESULTS_DIR    ?= results/paper_helix

# ccache, where a developer has it, makes rebuilds of several checkouts cheap; CI builds without it.
LAUNCHER       := $(if $(shell command -v ccache),-DCMAKE_CXX_COMPILER_LAUNCHER=ccache,)
# The Python module (docs/python.md) is built for $(PYTHON), the interpreter with Debian's NumPy.
CMAKE_FLAGS = -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) -DHELITRACK_WERROR=$(WERROR) $(LAUNCHER) \
              -DPython3_EXECUTABLE=$(PYTHON)

.PHONY: all deps build demo test bench test-sanitize fuzz mutation clean

all: build

deps:
	@bash scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS) > /dev/null
	@cmake --build $(BUILD_DIR) -j $(JOBS)

demo: build
	@$(BUILD_DIR)/bin/helitrack trim
	@$(BUILD_DIR)/bin/helitrack run config/paper_helix.yaml --out $(RESULTS_DIR)
	@$(PYTHON) tools/plot_run.py $(RESULTS_DIR)
	@echo "demo: results and figures in $(RESULTS_DIR)/ (summary.json, timeseries.csv, fig2..fig6 .png/.pdf)"

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

bench: build
	@mkdir -p $(BUILD_DIR)/bench
	@$(BUILD_DIR)/bin/helitrack_bench --benchmark_out=$(BUILD_DIR)/bench/results.json --benchmark_out_format=json \
	  --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
	@echo "benchmark results: $(BUILD_DIR)/bench/results.json"

# The sanitizer build: Clang (Debian's clang-14, also the fuzzing compiler), -O1 (what ASan recommends), line tables
# only (-g1: stack traces with file:line), and without NDEBUG so that Eigen's index and size assertions are checked
# too. Clang, because it compiles this code with ASan and UBSan about 1.6 times faster than GCC (CI's time budget;
# docs/testing.md), and because a second compiler's warnings find what GCC's miss; they are errors here as in the
# release build (Clang's warnings do not depend on the optimisation level, unlike GCC's maybe-uninitialized).
SANITIZE_CXX   ?= clang++-14
SANITIZE_FLAGS ?= -O1 -g1
test-sanitize: deps
	@cmake -S . -B $(SANITIZE_DIR) -G Ninja -DCMAKE_CXX_COMPILER=$(SANITIZE_CXX) -DCMAKE_BUILD_TYPE=Sanitize \
	  -DCMAKE_CXX_FLAGS_SANITIZE="$(SANITIZE_FLAGS)" -DHELITRACK_SANITIZE=ON -DHELITRACK_BUILD_BENCH=OFF \
	  -DHELITRACK_WERROR=$(WERROR) $(LAUNCHER) > /dev/null
	@cmake --build $(SANITIZE_DIR) -j $(JOBS)
	@cd $(SANITIZE_DIR) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS)

# Fuzzing of the settings loaders (docs/testing.md, "Fuzzing"): a clang + libFuzzer build in build-fuzz/ (the
# packages come from scripts/install-deps.sh), then FUZZ_SECONDS of fuzzing per loader. A missing clang or libFuzzer
# fails here (FUZZ_REQUIRE=1); tests/fuzz/run_fuzz.sh run by hand skips instead.
FUZZ_SECONDS ?= 60
fuzz: deps
	@FUZZ_REQUIRE=1 JOBS=$(JOBS) bash tests/fuzz/run_fuzz.sh $(FUZZ_SECONDS)

# Mutation testing (docs/testing.md): each mutant of tools/mutation.py built in a copy of the tree and run against the
# unit suite. Slow (minutes per mutant, one build at a time); not part of `make test` or CI.
MUTATION_ARGS ?=
mutation: deps
	@$(PYTHON) tools/mutation.py --report build-mutation/report.json $(MUTATION_ARGS)

clean:
	rm -rf $(BUILD_DIR) $(SANITIZE_DIR)
