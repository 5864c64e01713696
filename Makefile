# The two commands of README.md, and the pieces they are made of.
# `make run`  : install what is missing, build Release, run the main job.
# `make test` : install what is missing, build, run every test.
JOBS ?= $(shell nproc)
BUILD := build/release
ASAN := build/asan
BIN := $(BUILD)/bin/multiscope

.PHONY: run test build bench deps testdata test-asan clean docs-figures

deps:
	@scripts/install-deps.sh

build: deps
	@cmake --preset release -DMULTISCOPE_BUILD_TESTS=ON -DMULTISCOPE_BUILD_BENCH=ON >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# The main job on the built-in simulator (docs/experiments.md, "The demo").
run: build
	@$(BIN) demo --out out/demo --db out/parts.sqlite

testdata: deps
	@scripts/fetch-test-data.sh $(BUILD)/testdata

test: build testdata
	@ctest --test-dir $(BUILD) -j $(JOBS) --output-on-failure

# Same tests under AddressSanitizer and UBSan.
test-asan: deps testdata
	@cmake --preset asan >/dev/null
	@cmake --build $(ASAN) -j $(JOBS)
	@MULTISCOPE_TESTDATA=$(CURDIR)/$(BUILD)/testdata ctest --test-dir $(ASAN) -j $(JOBS) --output-on-failure

# The figures of docs/filter.md, from the real test images (not committed).
docs-figures: build testdata
	@scripts/docs-figures.sh $(BIN) $(BUILD)/testdata docs/figures

bench: build
	@$(BUILD)/bench/multiscope_bench --benchmark_counters_tabular=true

clean:
	rm -rf build out
