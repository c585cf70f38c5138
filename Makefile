# The human entry point. README's set-up is `make demo` and `make test`.
# Every target installs missing Debian packages first (scripts/install-deps).

# ccache keys on paths relative to the project, so clones in other folders
# (CI's) reuse what a developer's build cached.
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := true

BUILD     ?= build
JOBS      ?= 2
DEMO_OUT  ?= demo-out
CLI       := $(BUILD)/apps/cli/coverpath

FUZZ_SECONDS ?= 60

.PHONY: all deps build demo test test-slurm test-asan fuzz fuzz-seeds bench mutants install clean

all: build

deps:
	@scripts/install-deps

build: deps
	@cmake --preset default >/dev/null
	@cmake --build --preset default -j $(JOBS)

demo: build
	@part="$$(scripts/fetch-demo-part)" && \
	  echo "demo part: $$part (npm package stl-models 0.12.0, MIT; Stanford Bunny)" && \
	  $(CLI) plan "$$part" --cell examples/cell_setups.yaml -o $(DEMO_OUT) --force

test: build
	@ctest --preset default -j $(JOBS)

# coverpath batch --slurm on a one-node Slurm that the test starts and stops
# on this machine (as root: scripts/slurm-local); docs/batch.md.
test-slurm: build
	@tests/slurm/batch_on_slurm.sh $(CLI)

test-asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)
	@ctest --preset asan -j $(JOBS)

# libFuzzer on every input reader (clang-14, ASan + UBSan), FUZZ_SECONDS each,
# two at a time; FUZZ="ply cell" for some. Findings land in build-fuzz/findings/
# and fail the target. docs/testing.md, "Fuzzing".
fuzz: deps
	@cmake --preset fuzz >/dev/null
	@cmake --build --preset fuzz -j $(JOBS) | grep -v '^\[[0-9]*/[0-9]*\] ' || true
	@test -x build-fuzz/fuzz/fuzz_start || { echo "make fuzz: the harnesses did not build" >&2; exit 1; }
	@scripts/fuzz --seconds $(FUZZ_SECONDS) $(FUZZ)

# Writes the seed corpora (fuzz/corpus/*/seed-*) from the test code's fixtures.
fuzz-seeds: build
	@COVERPATH_FUZZ_SEEDS_OUT=fuzz/corpus $(BUILD)/tests/coverpath_tests --gtest_filter='FuzzSeeds.*' --gtest_brief=1

bench: build
	@for b in $(BUILD)/benchmarks/bench_*; do echo "== $$b"; COVERPATH_TEST_MESHES=$${COVERPATH_TEST_MESHES:-../shared/meshes} $$b; done

# Mutation check (not in CI: it rebuilds a scratch copy once per mutant). Runs
# the one-line bugs of tests/mutants.txt, ONLY="m01 m05" for some; the scratch
# copy is in /tmp/coverpath-mutants unless MUTANTS_DIR says. docs/testing.md.
mutants: deps
	@COVERPATH_TEST_MESHES=$${COVERPATH_TEST_MESHES:-../shared/meshes} scripts/mutants --jobs $(JOBS) \
	  $(if $(ONLY),--only "$(ONLY)") $(if $(MUTANTS_DIR),--scratch "$(MUTANTS_DIR)")

install: build
	@cmake --install $(BUILD) --prefix $(or $(PREFIX),/usr/local)

clean:
	rm -rf build build-asan build-fuzz .deps $(DEMO_OUT)
