# The two commands of README.md, and the pieces they are made of.
# `make run`  : install what is missing, build Release, run the main job.
# `make test` : install what is missing, build, run every test.
JOBS ?= $(shell nproc)
BUILD := build/release
ASAN := build/asan
TSAN := build/tsan
FUZZ := build/fuzz
# make fuzz: seconds per libFuzzer target (scripts/fuzz.sh); CI's form is short.
FUZZ_SECONDS ?= 60
CI_FUZZ_SECONDS := 30
FUZZ_PARSERS := fuzz_filter_pipeline fuzz_model_file fuzz_stage_replies fuzz_ome_tiff fuzz_rig_json \
  fuzz_master_script fuzz_web_api
BIN := $(BUILD)/bin/multiscope
# make soak: minutes of the whole station under two pages and a task every 30 s
# (tests/web/soak.mjs, docs/reliability.md); CI's form is short. make load: pages at once.
MINUTES ?= 10
CI_SOAK_MINUTES := 2
CLIENTS ?= 8
LOAD_MINUTES ?= 1
SOAK_ENV = MULTISCOPE_BIN=$(CURDIR)/$(BIN) MULTISCOPE_WEB_NODE_MODULES=$(CURDIR)/$(BUILD)/web/npm/node_modules
# The tests of the threaded code (ctest label "threaded"): what ThreadSanitizer runs.
TSAN_TARGETS := multiscope multiscope_web_page test_net test_nodes test_nodes_devices test_nodes_cameras test_web \
  test_stage test_track test_camera test_camera_gige test_record
# CI's forms of the sanitizer runs (.ci/run), sized to keep CI within its hour
# on two cores: only these test binaries are defined, built and run. ASan and
# UBSan: every library module's unit tests, the command line's bad-input
# tests and the nodes (malformed messages); not the paper's experiments at
# full size, the footage and recording runs through the binary, or the
# browser tests. ThreadSanitizer: the threaded code (messaging, nodes, stage
# drivers, cameras, the recorder's writer, the web node).
ASAN_CI_TESTS := test_geometry test_image test_match test_cli test_sim test_rig test_camera test_stage test_track \
  test_record test_control test_focus test_filter test_filter_cli test_net test_db test_cli_errors test_nodes \
  test_nodes_requests test_web
TSAN_CI_TESTS := test_net test_stage test_camera test_camera_gige test_record test_nodes test_nodes_devices \
  test_nodes_cameras test_web
empty :=
space := $(empty) $(empty)
list = $(subst $(space),;,$(strip $(1)))
ASAN_ENV = MULTISCOPE_TESTDATA=$(CURDIR)/$(BUILD)/testdata ASAN_OPTIONS=detect_leaks=1:abort_on_error=0
TSAN_ENV = MULTISCOPE_TESTDATA=$(CURDIR)/$(BUILD)/testdata \
  TSAN_OPTIONS="suppressions=$(CURDIR)/tests/tsan.supp halt_on_error=1 second_deadlock_stack=1"
FORMATTED := $(shell git ls-files '*.cpp' '*.h' 2>/dev/null)

.PHONY: run test build bench deps testdata test-asan test-tsan ci-asan ci-tsan fuzz ci-fuzz soak ci-soak load format \
  check-format clean docs-figures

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
	@cmake --preset asan -DMULTISCOPE_TEST_BINARIES= >/dev/null
	@cmake --build $(ASAN) -j $(JOBS)
	@$(ASAN_ENV) ctest --test-dir $(ASAN) -j $(JOBS) --output-on-failure

# The threaded code's tests (nodes, web, stage, tracker, cameras, recorder)
# under ThreadSanitizer; tests/tsan.supp names what it cannot see into.
test-tsan: deps testdata
	@cmake --preset tsan -DMULTISCOPE_TEST_BINARIES= >/dev/null
	@cmake --build $(TSAN) -j $(JOBS) --target $(TSAN_TARGETS)
	@$(TSAN_ENV) ctest --test-dir $(TSAN) -L threaded -j $(JOBS) --output-on-failure

# CI's forms (ASAN_CI_TESTS, TSAN_CI_TESTS above).
ci-asan: deps testdata
	@cmake --preset asan -DMULTISCOPE_TEST_BINARIES="$(call list,$(ASAN_CI_TESTS))" >/dev/null
	@cmake --build $(ASAN) -j $(JOBS)
	@$(ASAN_ENV) ctest --test-dir $(ASAN) -j $(JOBS) --output-on-failure

ci-tsan: deps testdata
	@cmake --preset tsan -DMULTISCOPE_TEST_BINARIES="$(call list,$(TSAN_CI_TESTS))" >/dev/null
	@cmake --build $(TSAN) -j $(JOBS)
	@$(TSAN_ENV) ctest --test-dir $(TSAN) -L threaded -j $(JOBS) --output-on-failure

# libFuzzer on every parser and request handler (fuzz/, docs/reliability.md):
# clang-14 with ASan and UBSan, only the libraries the targets need, each
# target run FUZZ_SECONDS from a scratch copy of its seeds (FUZZ_TARGETS:
# only these, e.g. FUZZ_TARGETS="fuzz_web_api fuzz_rig_json"). CI's form
# runs each for CI_FUZZ_SECONDS.
fuzz: deps
	@cmake --preset fuzz >/dev/null
	@cmake --build $(FUZZ) -j $(JOBS) --target $(or $(FUZZ_TARGETS),fuzz_targets)
	@scripts/fuzz.sh $(FUZZ) $(FUZZ_SECONDS) $(FUZZ_TARGETS)

# CI's form: the parsers' targets only (the nodes' handlers would build the
# whole library a fourth time in CI), each for CI_FUZZ_SECONDS.
ci-fuzz:
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=$(CI_FUZZ_SECONDS) FUZZ_TARGETS="$(FUZZ_PARSERS)"

# The station soaked: serve with the web node, two pages in Chromium, the
# streams at 30 fps, a selective-FOV task every 30 s; the JSON report (memory,
# CPU, frame rate and delays per page, tasks, errors) in build/release/soak/.
soak: build
	@mkdir -p $(BUILD)/soak
	@$(SOAK_ENV) node tests/web/soak.mjs --minutes $(MINUTES) --out $(BUILD)/soak/soak-$(MINUTES)min.json

ci-soak:
	@$(MAKE) --no-print-directory soak MINUTES=$(CI_SOAK_MINUTES)

# CLIENTS pages at once, no tasks: the frame rate each gets and each node's CPU (a report, no bounds).
load: build
	@mkdir -p $(BUILD)/soak
	@$(SOAK_ENV) node tests/web/soak.mjs --minutes $(LOAD_MINUTES) --clients $(CLIENTS) --task-every 0 --warm-up 15 \
	  --report-only --out $(BUILD)/soak/load-$(CLIENTS)clients.json

# Formatting (.clang-format, Debian's clang-format).
format:
	@clang-format -i $(FORMATTED)

check-format:
	@clang-format --dry-run --Werror $(FORMATTED) && echo "check-format: $(words $(FORMATTED)) files formatted"

# The figures of docs/filter.md, from the real test images (not committed).
docs-figures: build testdata
	@scripts/docs-figures.sh $(BIN) $(BUILD)/testdata docs/figures

bench: build
	@$(BUILD)/bench/multiscope_bench --benchmark_counters_tabular=true

clean:
	rm -rf build out
