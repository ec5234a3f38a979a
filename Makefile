# tessera — top-level driver. `make demo` and `make test` work on a fresh Debian 12 machine.
SHELL := /bin/bash
JOBS ?= $(shell nproc)
BUILD ?= build
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
TSAN_BUILD ?= build-tsan
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

# Exactly the Debian packages tessera needs: toolchain, libraries, test corpus, bench peers, fuzzing runtime.
DEB_PACKAGES := cmake ninja-build g++ clang libclang-rt-14-dev pkg-config \
	libfmt-dev libcli11-dev libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev libpng-dev \
	libcgal-demo assimp-testmodels \
	libdraco-dev libmeshoptimizer-dev libopenctm-dev libzstd-dev

.PHONY: all deps bench-deps build test test-unit test-asan test-tsan test-fuzz demo bench clean
all: build

deps:
	@missing=$$(for p in $(DEB_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "make deps: installing $$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	else echo "make deps: all $(words $(DEB_PACKAGES)) packages present"; fi

# Peers of scripts/compare_meshlab.sh (MeshLab is large, so `make deps` leaves it out) and gnuplot for the
# rate-distortion plots of bench_rd: `make bench-deps`.
BENCH_PACKAGES := meshlab xvfb xauth gnuplot-nox

bench-deps: deps
	@missing=$$(for p in $(BENCH_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "make bench-deps: installing $$missing"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	else echo "make bench-deps: all $(words $(BENCH_PACKAGES)) packages present"; fi

$(BUILD)/build.ninja:
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DTESSERA_WERROR=$(if $(CI),ON,OFF)

build: $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS)

test-unit: deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DTESSERA_WERROR=ON
	cmake --build $(BUILD) -j $(JOBS)
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-asan: deps
	cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTESSERA_SANITIZE=ON -DTESSERA_WERROR=ON
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  TESSERA_SANITIZER_BUILD=1 ctest --output-on-failure -j $(JOBS)

# The multi-threaded code paths (the default encoder's geometry trials, the fast codec's pipelined decode) under
# ThreadSanitizer (without -Werror: GCC's TSan instrumentation raises a false maybe-uninitialized in prediction.cpp).
test-tsan: deps
	cmake -S . -B $(TSAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTESSERA_WERROR=OFF -DTESSERA_BUILD_BENCH=OFF \
	  -DCMAKE_CXX_FLAGS=-fsanitize=thread -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread
	cmake --build $(TSAN_BUILD) -j $(JOBS) --target test_fast test_codec_threads
	cd $(TSAN_BUILD) && for t in test_fast test_codec_threads; do \
	  TSAN_OPTIONS=halt_on_error=1 TESSERA_SANITIZER_BUILD=1 ./$$t || exit 1; done

test-fuzz: deps
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTESSERA_BUILD_FUZZ=ON -DTESSERA_BUILD_TESTS=OFF
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_all
	./scripts/fuzz.sh $(FUZZ_BUILD)/fuzz

test: test-unit test-asan test-tsan test-fuzz

demo: deps build
	@./scripts/demo.sh $(BUILD)

bench: deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DTESSERA_BUILD_BENCH=ON
	cmake --build $(BUILD) -j $(JOBS)
	@./scripts/bench.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(TSAN_BUILD) $(FUZZ_BUILD)
