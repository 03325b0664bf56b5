# harmodt: the two set-up commands (`make demo`, `make test`) and helpers.
# Every target installs the Debian dependencies first (a no-op when present).
BUILD ?= build
JOBS ?= 2
THREADS ?= 2
export OMP_NUM_THREADS ?= $(THREADS)
# OpenBLAS picks the kernels for this CPU itself (on this AVX-512 machine its AVX-512 kernels run the
# paper-size training step about 1.5x faster than the Haswell ones). An OPENBLAS_CORETYPE inherited
# from the environment is dropped so it cannot pin slower kernels; BLAS_CORE=NAME pins one on purpose
# (e.g. `make bench BLAS_CORE=Haswell`).
BLAS_CORE ?=
ifeq ($(BLAS_CORE),)
unexport OPENBLAS_CORETYPE
else
export OPENBLAS_CORETYPE := $(BLAS_CORE)
endif

.PHONY: deps configure build demo test bench format clean

deps:
	@./scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

# The main job: a short end-to-end run on data it makes itself (see README "The main job").
demo: build
	@./scripts/demo.sh $(BUILD)

test: build
	@cd $(BUILD) && ctest --output-on-failure -j 1 --timeout 1500

bench: build
	@for b in $(BUILD)/*_bench; do echo "== $$b"; $$b --benchmark_min_time=1; done

format:
	@clang-format -i $$(git ls-files '*.cc' '*.h')

clean:
	rm -rf $(BUILD)
