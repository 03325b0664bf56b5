# harmodt: the two set-up commands (`make demo`, `make test`) and helpers.
# Every target installs the Debian dependencies first (a no-op when present).
BUILD ?= build
JOBS ?= 2
THREADS ?= 2
export OMP_NUM_THREADS ?= $(THREADS)
# The run targets (demo, bench) let OpenBLAS pick the kernels for this CPU (on this AVX-512 machine
# its AVX-512 kernels run the paper-size training step about 1.35x faster than the Haswell ones):
# an OPENBLAS_CORETYPE inherited from the environment is dropped for them; BLAS_CORE=NAME pins a set
# on purpose (e.g. `make bench BLAS_CORE=Haswell`). `make test` keeps the environment as given: the
# suite passes with any kernel set.
BLAS_CORE ?=
BLAS_ENV := $(if $(BLAS_CORE),OPENBLAS_CORETYPE=$(BLAS_CORE),-u OPENBLAS_CORETYPE)

.PHONY: deps configure build demo test bench format clean

deps:
	@./scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

# The main job: a short end-to-end run on data it makes itself (see README "The main job").
demo: build
	@env $(BLAS_ENV) ./scripts/demo.sh $(BUILD)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 1500

bench: build
	@for b in $(BUILD)/*_bench; do echo "== $$b"; env $(BLAS_ENV) $$b --benchmark_min_time=1; done

format:
	@clang-format -i $$(git ls-files '*.cc' '*.h')

clean:
	rm -rf $(BUILD)
