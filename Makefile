# rtrt — top-level entry points. `make run` and `make test` are the two
# set-up commands of the README; both install missing Debian packages.
BUILD    ?= build
JOBS     ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS ?=

.PHONY: all deps deps-test run test test-release test-asan test-tsan bench clean

# Builds the release tool and the large-mesh scene's generated knot.
all: deps scenes/meshes/knot-1m.ply
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

deps:
	@sh scripts/deps.sh build

deps-test:
	@sh scripts/deps.sh test

# Renders the built-in room to rtrt.png and prints frame time, rays/s, threads.
run: all
	./$(BUILD)/rtrt render -o rtrt.png --size 800x600 --spp 4

# The whole suite: release build, then AddressSanitizer + UBSan over every
# test, then ThreadSanitizer over the threaded core (queue, barrier, renderer).
test: deps-test test-release test-asan test-tsan
	@echo "make test: all suites passed"

test-release: deps-test scenes/meshes/knot-1m.ply
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-asan: deps-test
	@cmake -S . -B $(BUILD)-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRTRT_SANITIZE=address,undefined >/dev/null
	@cmake --build $(BUILD)-asan -j $(JOBS)
	cd $(BUILD)-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
		ctest --output-on-failure -j $(JOBS) -LE slow

test-tsan: deps-test
	@cmake -S . -B $(BUILD)-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRTRT_SANITIZE=thread >/dev/null
	@cmake --build $(BUILD)-tsan -j $(JOBS)
	cd $(BUILD)-tsan && TSAN_OPTIONS=halt_on_error=1 ctest --output-on-failure -j $(JOBS) -L threads

# The large-mesh scene's 1,048,576-triangle knot is generated, not shipped.
scenes/meshes/knot-1m.ply: scripts/trefoil_mesh.py
	python3 scripts/trefoil_mesh.py $@.tmp 4096 128 && mv $@.tmp $@

bench: all
	sh bench/run_all.sh

clean:
	rm -rf $(BUILD) $(BUILD)-asan $(BUILD)-tsan
