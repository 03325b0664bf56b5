# HARMODT_CORE_ONLY=ON (included by CMakeLists.txt, which then stops): the model, iql, masks, run,
# dist and train modules, core and the synthetic data in one static library harmodt_core, and the
# GoogleTest suites of tests/masks, tests/model and tests/train. Only LibTorch is required (README
# "Building for a GPU machine"): no MuJoCo, HDF5, PNG/EGL/OpenGL, CLI11, pybind11, no CLI, no
# Python module, no install rules, no benchmarks (they need Google Benchmark).
#
# Dependencies:
# - LibTorch: find_package(Torch) (CMAKE_PREFIX_PATH=torch.utils.cmake_prefix_path), or, where
#   PyTorch's CMake config fails (a CUDA wheel on a machine without the CUDA toolkit),
#   -DHARMODT_TORCH_ROOT=<dirname of torch.__file__> -DHARMODT_TORCH_CXX11_ABI=<0|1>
#   (torch._C._GLIBCXX_USE_CXX11_ABI): headers and libraries taken from that folder directly.
# - fmt, nlohmann_json, GoogleTest: find_package first; else the copies under HARMODT_FETCH_DIR
#   (scripts/prepare_gpu_deps.sh: include/fmt used header-only, include/nlohmann, googletest/
#   built with add_subdirectory); for fmt, last, the headers PyTorch ships in its include/fmt.
# - BLAS (sgemm_ in model/attention.cc): libblas/libopenblas when found, else LibTorch's own
#   (PyTorch's x86 wheels link MKL statically and export its symbols).
# - OpenMP (core/threads.cc includes <omp.h>) and Threads when found.
set(HARMODT_WARNINGS -Wall -Wextra -Wno-unused-parameter)  # as CMakeLists.txt
set(HARMODT_FETCH_DIR "" CACHE PATH "Header-only fmt/nlohmann and GoogleTest sources (scripts/prepare_gpu_deps.sh)")
set(HARMODT_TORCH_ROOT "" CACHE PATH "PyTorch package folder, used without its CMake config")
set(HARMODT_TORCH_CXX11_ABI "1" CACHE STRING "_GLIBCXX_USE_CXX11_ABI of LibTorch under HARMODT_TORCH_ROOT")

if(HARMODT_TORCH_ROOT)
  set(_tl ${HARMODT_TORCH_ROOT}/lib)
  foreach(f ${_tl}/libtorch.so ${_tl}/libtorch_cpu.so ${_tl}/libc10.so
            ${HARMODT_TORCH_ROOT}/include/torch/csrc/api/include/torch/torch.h)
    if(NOT EXISTS ${f})
      message(FATAL_ERROR "HARMODT_TORCH_ROOT=${HARMODT_TORCH_ROOT}: ${f} is missing")
    endif()
  endforeach()
  add_library(harmodt_torch INTERFACE)
  target_include_directories(harmodt_torch SYSTEM INTERFACE ${HARMODT_TORCH_ROOT}/include
                                                            ${HARMODT_TORCH_ROOT}/include/torch/csrc/api/include)
  # libtorch_cuda registers the CUDA kernels when loaded: kept although nothing refers to it.
  set(_cuda "")
  foreach(l torch_cuda c10_cuda)
    if(EXISTS ${_tl}/lib${l}.so)
      list(APPEND _cuda "-Wl,--no-as-needed,${_tl}/lib${l}.so,--as-needed")
    endif()
  endforeach()
  target_link_libraries(harmodt_torch INTERFACE ${_cuda} ${_tl}/libtorch.so ${_tl}/libtorch_cpu.so ${_tl}/libc10.so)
  set(TORCH_LIBRARIES harmodt_torch)
  set(TORCH_CXX_FLAGS "-D_GLIBCXX_USE_CXX11_ABI=${HARMODT_TORCH_CXX11_ABI}")
  message(STATUS "LibTorch from ${HARMODT_TORCH_ROOT} without its CMake config (CUDA libraries: ${_cuda})")
else()
  find_package(Torch REQUIRED)
  message(STATUS "LibTorch: ${TORCH_INSTALL_PREFIX} (${TORCH_CXX_FLAGS})")
endif()
# Everything, GoogleTest included, compiles with LibTorch's libstdc++ ABI.
separate_arguments(_torch_flags UNIX_COMMAND "${TORCH_CXX_FLAGS}")
add_compile_options(${_torch_flags})

find_package(Threads)
find_package(OpenMP)
find_library(HARMODT_BLAS NAMES blas openblas)

find_package(fmt QUIET)
if(NOT fmt_FOUND)
  set(_fmt_dir "")
  if(HARMODT_FETCH_DIR AND EXISTS ${HARMODT_FETCH_DIR}/include/fmt/format.h)
    set(_fmt_dir ${HARMODT_FETCH_DIR}/include)
  elseif(HARMODT_TORCH_ROOT AND EXISTS ${HARMODT_TORCH_ROOT}/include/fmt/format.h)
    set(_fmt_dir ${HARMODT_TORCH_ROOT}/include)
  elseif(TORCH_INSTALL_PREFIX AND EXISTS ${TORCH_INSTALL_PREFIX}/include/fmt/format.h)
    set(_fmt_dir ${TORCH_INSTALL_PREFIX}/include)
  else()
    message(FATAL_ERROR "fmt not found: install libfmt-dev or pass -DHARMODT_FETCH_DIR (scripts/prepare_gpu_deps.sh)")
  endif()
  # A plain -I: searched before LibTorch's -isystem folders, so these headers win over its copy.
  add_library(harmodt_fmt INTERFACE)
  target_include_directories(harmodt_fmt INTERFACE ${_fmt_dir})
  target_compile_definitions(harmodt_fmt INTERFACE FMT_HEADER_ONLY)
  add_library(fmt::fmt ALIAS harmodt_fmt)
  message(STATUS "fmt: header-only from ${_fmt_dir}")
endif()

find_package(nlohmann_json QUIET)
if(NOT nlohmann_json_FOUND)
  if(NOT (HARMODT_FETCH_DIR AND EXISTS ${HARMODT_FETCH_DIR}/include/nlohmann/json.hpp))
    message(FATAL_ERROR "nlohmann_json not found: install nlohmann-json3-dev or pass -DHARMODT_FETCH_DIR")
  endif()
  add_library(harmodt_json INTERFACE)
  target_include_directories(harmodt_json INTERFACE ${HARMODT_FETCH_DIR}/include)
  add_library(nlohmann_json::nlohmann_json ALIAS harmodt_json)
  message(STATUS "nlohmann_json: from ${HARMODT_FETCH_DIR}/include")
endif()

# core minus assets.cc (the embedded MJCF models, generated from assets/ for the environments);
# data: the Dataset, the sampler and the synthetic generator (no HDF5 or npz).
file(GLOB core_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/harmodt/core/*.cc)
list(REMOVE_ITEM core_sources ${PROJECT_SOURCE_DIR}/src/harmodt/core/assets.cc)
list(APPEND core_sources ${PROJECT_SOURCE_DIR}/src/harmodt/data/dataset.cc
  ${PROJECT_SOURCE_DIR}/src/harmodt/data/sampler.cc ${PROJECT_SOURCE_DIR}/src/harmodt/data/synthetic.cc)
foreach(d model iql masks run dist train)
  file(GLOB_RECURSE s CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/harmodt/${d}/*.cc)
  list(APPEND core_sources ${s})
endforeach()

add_library(harmodt_core STATIC ${core_sources})
target_include_directories(harmodt_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_options(harmodt_core PRIVATE ${HARMODT_WARNINGS})
target_compile_definitions(harmodt_core PUBLIC HARMODT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # tests
target_link_libraries(harmodt_core PUBLIC fmt::fmt nlohmann_json::nlohmann_json ${TORCH_LIBRARIES})
if(HARMODT_BLAS)
  target_link_libraries(harmodt_core PUBLIC ${HARMODT_BLAS})
else()
  message(STATUS "No libblas: sgemm_ must come from LibTorch")
endif()
if(TARGET OpenMP::OpenMP_CXX)
  target_link_libraries(harmodt_core PUBLIC OpenMP::OpenMP_CXX)
endif()
if(TARGET Threads::Threads)
  target_link_libraries(harmodt_core PUBLIC Threads::Threads)
endif()
target_precompile_headers(harmodt_core PRIVATE <torch/torch.h>)
# As in the full build: the hot element kernels round like the scalar formula (no FMA
# contraction), so they compile with their own flags and without the precompiled header.
set(HARMODT_KERNEL_SOURCES ${PROJECT_SOURCE_DIR}/src/harmodt/masks/kernels.cc
                           ${PROJECT_SOURCE_DIR}/src/harmodt/model/row_kernels.cc
                           ${PROJECT_SOURCE_DIR}/src/harmodt/model/bf16_gemm.cc
                           ${PROJECT_SOURCE_DIR}/src/harmodt/masks/select.cc)
set_source_files_properties(${HARMODT_KERNEL_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-Wno-psabi" SKIP_PRECOMPILE_HEADERS ON)

# The training timings without Google Benchmark (bench/step_timer.cc; scripts/gpu_check.sh runs it).
add_executable(step_timer ${PROJECT_SOURCE_DIR}/bench/step_timer.cc)
target_compile_options(step_timer PRIVATE ${HARMODT_WARNINGS})
target_link_libraries(step_timer PRIVATE harmodt_core)
target_precompile_headers(step_timer REUSE_FROM harmodt_core)

if(HARMODT_BUILD_TESTS)
  enable_testing()
  find_package(GTest QUIET)
  if(NOT GTest_FOUND)
    if(NOT (HARMODT_FETCH_DIR AND EXISTS ${HARMODT_FETCH_DIR}/googletest/CMakeLists.txt))
      message(FATAL_ERROR "GoogleTest not found: install libgtest-dev libgmock-dev, pass -DHARMODT_FETCH_DIR "
                          "or -DHARMODT_BUILD_TESTS=OFF")
    endif()
    set(INSTALL_GTEST OFF)  # normal variables: googletest sets CMP0077
    set(BUILD_GMOCK ON)
    add_subdirectory(${HARMODT_FETCH_DIR}/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
    message(STATUS "GoogleTest: built from ${HARMODT_FETCH_DIR}/googletest")
  endif()
  include(GoogleTest)
  # As the full build, one program per folder, minus the files that need more than this build:
  #   tests/train/cli_test.cc   runs the harmodt CLI (tests/support/cli.h)
  # tests/masks and tests/model need nothing else. HARMODT_TEST_DEVICE=cuda moves the train tests'
  # runs (tests/support/tiny_run.h) to the GPU; the other tests run on the CPU.
  set(HARMODT_CORE_TEST_EXCLUDE ${PROJECT_SOURCE_DIR}/tests/train/cli_test.cc)
  foreach(mod masks model train)
    file(GLOB srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${mod}/*_test.cc)
    list(REMOVE_ITEM srcs ${HARMODT_CORE_TEST_EXCLUDE})
    add_executable(harmodt_${mod}_tests ${srcs})
    target_compile_options(harmodt_${mod}_tests PRIVATE ${HARMODT_WARNINGS})
    target_include_directories(harmodt_${mod}_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # support/
    target_link_libraries(harmodt_${mod}_tests PRIVATE harmodt_core GTest::gtest_main GTest::gmock)
    target_precompile_headers(harmodt_${mod}_tests REUSE_FROM harmodt_core)
    target_compile_definitions(harmodt_${mod}_tests PRIVATE HARMODT_BUILD_DIR="${CMAKE_BINARY_DIR}")
    gtest_discover_tests(harmodt_${mod}_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 120)
  endforeach()
endif()
