# asmplan: `make run` plans the bundled sample, `make test` builds and runs the test suite.
# Both first install any missing Debian package (scripts/install-deps), then build with CMake.
BUILD ?= build
JOBS ?= 2
SAMPLE ?= samples/bolted
OUT ?= out/$(notdir $(SAMPLE))

.PHONY: deps build run test bench clean

deps:
	@./scripts/install-deps

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS)

STAGES = asmplan asmplan-import asmplan-contacts asmplan-plan asmplan-render

# `make run` builds only the driver and the stages it runs (not the tests).
run: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j$(JOBS) --target $(STAGES)
	$(BUILD)/bin/asmplan run $(SAMPLE) -o $(OUT)

# After the tests, a short fuzz pass (scripts/fuzz) when clang and libFuzzer are installed (scripts/install-deps
# installs them): a fixed seed (FUZZ_SEED, libFuzzer's -seed), a fixed number of runs per target and fresh
# corpora, so that a faster machine does not run further than ours (about 10 s per target here; FUZZ_SECONDS
# caps each one; FUZZ_PASS=0 skips the pass; docs/reliability.md says how close to deterministic it is). Campaigns (scripts/fuzz alone) draw a
# random seed and grow their corpora. Without clang++ or the libFuzzer runtime `make test` fails (it does not
# skip): scripts/install-deps installs both, so a missing one is a broken machine, not an optional extra. The pass
# is built with the clang++ checked here, whatever CC/CXX the environment names (CI often sets CXX=g++).
FUZZ_SEED ?= 1
FUZZ_PASS ?= 1
FUZZ_TARGETS ?= --target manifest:150000 --target assembly:80000 --target contacts:25000 --target plan:80000 \
  --target meshstore:300000 --target import_stl:2500 --target import_obj:400 --target import_ply:35000 --target precheck:10000
FUZZ_SECONDS ?= 120
# CTEST_EXCLUDE: a ctest -E regex of tests to leave out (none by default; e.g. CTEST_EXCLUDE=WorkflowSlurm skips
# the real-Slurm tests, about 6 minutes).
CTEST_EXCLUDE ?=
test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS) $(if $(CTEST_EXCLUDE),-E '$(CTEST_EXCLUDE)')
	@if [ "$(FUZZ_PASS)" = 0 ]; then echo "make test: fuzz pass skipped (FUZZ_PASS=0)"; \
	elif command -v clang++ >/dev/null && ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then \
	  CC=clang CXX=clang++ FUZZ_SEED=$(FUZZ_SEED) ./scripts/fuzz --fresh-corpus --seconds $(FUZZ_SECONDS) --jobs $(JOBS) $(FUZZ_TARGETS); \
	else echo "make test: the fuzz pass cannot run: clang++ or libclang_rt.fuzzer-x86_64.a (Debian: clang," \
	  "libclang-rt-14-dev; scripts/install-deps installs them) is missing; FUZZ_PASS=0 skips the pass" >&2; exit 1; fi

bench: build
	@./scripts/install-deps --bench
	./bench/run

clean:
	rm -rf $(BUILD)
