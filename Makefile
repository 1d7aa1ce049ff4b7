# rtrt — top-level entry points. `make run` and `make test` are the two
# set-up commands of the README; both install missing Debian packages.
BUILD    ?= build
JOBS     ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS ?=

.PHONY: all deps deps-test install run test test-release test-asan test-tsan bench clean fuzz fuzz-build test-fuzz

# Builds the release tool (and the large-mesh scene's generated knot).
all: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

deps:
	@sh scripts/deps.sh build

# Installs the library, header, tool, viewer, pkg-config and CMake package
# files, man page, bash completion and the Python module under PREFIX.
PREFIX ?= /usr/local
install: all
	cmake --install $(BUILD) --prefix $(PREFIX)

deps-test:
	@sh scripts/deps.sh test

# Renders the built-in room to rtrt.png and prints frame time, rays/s, threads.
run: all
	./$(BUILD)/rtrt render -o rtrt.png --size 800x600 --spp 4

# The whole suite: release build, then AddressSanitizer + UBSan over every
# test but those labelled slow (release only: the big model suite, MPI input
# and exit cases, the generated docs), then ThreadSanitizer over every
# threaded path (label threads: queue, barrier, frames, frameless, volumes,
# viewer loop, MPI driver), then the fuzzers over their corpora.
test: deps-test test-release test-asan test-tsan test-fuzz
	@echo "make test: all suites passed"

test-release: deps-test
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

# libFuzzer harnesses for every parser (tests/fuzz, clang only; skipped with
# a message without clang's libFuzzer). test-fuzz: each harness over its
# checked-in corpus plus 5 s of fresh inputs (ctest label "fuzz"); fuzz:
# each for FUZZ_SECONDS (default 60), one after another, new inputs kept in
# $(BUILD)-fuzz/corpus-NAME.
FUZZ_SECONDS ?= 60
FUZZ_HARNESSES = scene nrrd nifti raw mesh texture plot simulate cli

fuzz-build:
	@if ! command -v clang >/dev/null 2>&1; then echo "fuzz: no clang (Debian: clang), harnesses skipped"; exit 0; fi; \
	CC=clang cmake -S . -B $(BUILD)-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRTRT_SANITIZE=address,undefined \
		-DRTRT_FUZZ=ON >/dev/null && \
	if grep -q '^RTRT_HAVE_LIBFUZZER:INTERNAL=1' $(BUILD)-fuzz/CMakeCache.txt; then \
		cmake --build $(BUILD)-fuzz -j $(JOBS) --target $(addprefix fuzz_,$(FUZZ_HARNESSES)); \
	else echo "fuzz: clang cannot link -fsanitize=fuzzer, harnesses skipped"; fi

test-fuzz: fuzz-build
	@if [ -x $(BUILD)-fuzz/fuzz_scene ]; then cd $(BUILD)-fuzz && ctest --output-on-failure -j $(JOBS) -L fuzz; fi

fuzz: fuzz-build
	@[ -x $(BUILD)-fuzz/fuzz_scene ] || exit 0; \
	for h in $(FUZZ_HARNESSES); do \
		mkdir -p $(BUILD)-fuzz/corpus-$$h && \
		(cd $(BUILD)-fuzz && FUZZ_WORK=corpus-$$h nice sh ../tests/fuzz/run_fuzz.sh ./fuzz_$$h \
			../tests/fuzz/corpus/$$h $(FUZZ_SECONDS)) || exit 1; \
	done

bench: all
	sh bench/run_all.sh

clean:
	rm -rf $(BUILD) $(BUILD)-asan $(BUILD)-tsan $(BUILD)-fuzz
