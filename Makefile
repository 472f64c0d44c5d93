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

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

bench: build
	@./scripts/install-deps --bench
	./bench/run

clean:
	rm -rf $(BUILD)
