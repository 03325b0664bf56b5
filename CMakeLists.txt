# harmodt: Harmony Multi-Task Decision Transformer in C++ (LibTorch + MuJoCo + HDF5).
cmake_minimum_required(VERSION 3.25)
project(harmodt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
option(HARMODT_BUILD_TESTS "Build the GoogleTest suites" ON)
option(HARMODT_BUILD_BENCH "Build the Google Benchmark programs" ON)

find_package(Torch REQUIRED)
find_package(mujoco REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_library(EGL_LIBRARY EGL REQUIRED)
find_library(OPENGL_LIBRARY OpenGL REQUIRED)

set(HARMODT_WARNINGS -Wall -Wextra -Wno-unused-parameter)

# Two libraries: harmodt_base (no LibTorch: core, envs, data, report) and harmodt_nn (LibTorch:
# model, masks, run, train, eval, collect, sweep, and core's torch_*.cc). Keeping torch out of the
# base library keeps its translation units cheap; harmodt_nn uses a precompiled torch header.
set(HARMODT_BASE_DIRS core envs data report)
set(HARMODT_NN_DIRS model masks run train eval collect sweep)

set(base_sources "")
foreach(d ${HARMODT_BASE_DIRS})
  file(GLOB_RECURSE s CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/harmodt/${d}/*.cc)
  list(APPEND base_sources ${s})
endforeach()
file(GLOB core_torch_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/harmodt/core/torch_*.cc)
list(REMOVE_ITEM base_sources ${core_torch_sources})
set(nn_sources ${core_torch_sources})
foreach(d ${HARMODT_NN_DIRS})
  file(GLOB_RECURSE s CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/harmodt/${d}/*.cc)
  list(APPEND nn_sources ${s})
endforeach()

add_library(harmodt_base STATIC ${base_sources})
target_include_directories(harmodt_base PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_options(harmodt_base PRIVATE ${HARMODT_WARNINGS})
target_compile_definitions(harmodt_base PUBLIC HARMODT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(harmodt_base PUBLIC mujoco::mujoco ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES}
  fmt::fmt nlohmann_json::nlohmann_json Threads::Threads OpenMP::OpenMP_CXX PNG::PNG ZLIB::ZLIB ${EGL_LIBRARY} ${OPENGL_LIBRARY})
target_include_directories(harmodt_base PUBLIC ${HDF5_INCLUDE_DIRS})

add_library(harmodt_nn STATIC ${nn_sources})
target_include_directories(harmodt_nn PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_options(harmodt_nn PRIVATE ${HARMODT_WARNINGS})
# The attention kernel calls sgemm_ of the BLAS LibTorch uses (libblas.so.3 -> OpenBLAS).
find_library(HARMODT_BLAS NAMES blas REQUIRED)
target_link_libraries(harmodt_nn PUBLIC harmodt_base ${TORCH_LIBRARIES} ${HARMODT_BLAS})
target_precompile_headers(harmodt_nn PRIVATE <torch/torch.h>)
# Hot element kernels: vectorised loops (target_clones) that must round like the scalar formula on
# every CPU (no FMA contraction) and may vectorise sqrt (no errno). Their flags differ from the
# precompiled header's, so they compile without it.
set(HARMODT_KERNEL_SOURCES ${PROJECT_SOURCE_DIR}/src/harmodt/masks/kernels.cc
                           ${PROJECT_SOURCE_DIR}/src/harmodt/model/row_kernels.cc
                           ${PROJECT_SOURCE_DIR}/src/harmodt/masks/select.cc)
set_source_files_properties(${HARMODT_KERNEL_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-Wno-psabi" SKIP_PRECOMPILE_HEADERS ON)

# Embedded assets (MJCF models): every file under assets/ becomes a string in the binary.
file(GLOB_RECURSE asset_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/*)
set(asset_cc ${CMAKE_BINARY_DIR}/generated/assets.cc)
add_custom_command(OUTPUT ${asset_cc}
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/assets -DOUT=${asset_cc}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${asset_files} ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake)
target_sources(harmodt_base PRIVATE ${asset_cc})

file(GLOB app_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/harmodt/*.cc)
add_executable(harmodt ${app_sources})
target_compile_options(harmodt PRIVATE ${HARMODT_WARNINGS})
target_link_libraries(harmodt PRIVATE harmodt_nn CLI11::CLI11)
target_precompile_headers(harmodt REUSE_FROM harmodt_nn)

# The Python module `harmodt` (python/module.cc, docs/python.md) for Debian's /usr/bin/python3 with
# Debian's pybind11: build/python/harmodt.*.so, used with PYTHONPATH=build/python. It links
# harmodt_base only (environments, datasets), so that library is built position-independent.
option(HARMODT_BUILD_PYTHON "Build the harmodt Python module" ON)
if(HARMODT_BUILD_PYTHON)
  if(NOT PYTHON_EXECUTABLE)
    set(PYTHON_EXECUTABLE /usr/bin/python3)  # the python3 first on PATH may be another interpreter
  endif()
  find_package(pybind11 CONFIG REQUIRED)
  set_target_properties(harmodt_base PROPERTIES POSITION_INDEPENDENT_CODE ON)
  pybind11_add_module(harmodt_python MODULE NO_EXTRAS ${PROJECT_SOURCE_DIR}/python/module.cc)  # no LTO
  set_target_properties(harmodt_python PROPERTIES OUTPUT_NAME harmodt
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
  target_compile_options(harmodt_python PRIVATE ${HARMODT_WARNINGS})
  target_link_libraries(harmodt_python PRIVATE harmodt_base)
endif()

if(HARMODT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test program per module folder: tests/<module>/*_test.cc -> harmodt_<module>_tests.
  file(GLOB test_dirs LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/tests/*)
  foreach(dir ${test_dirs})
    if(IS_DIRECTORY ${dir})
      get_filename_component(mod ${dir} NAME)
      file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*_test.cc)
      if(srcs)
        add_executable(harmodt_${mod}_tests ${srcs})
        target_compile_options(harmodt_${mod}_tests PRIVATE ${HARMODT_WARNINGS})
        target_include_directories(harmodt_${mod}_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # support/
        target_link_libraries(harmodt_${mod}_tests PRIVATE harmodt_nn GTest::gtest_main GTest::gmock)
        target_precompile_headers(harmodt_${mod}_tests REUSE_FROM harmodt_nn)
        gtest_discover_tests(harmodt_${mod}_tests
          WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
          PROPERTIES ENVIRONMENT "HARMODT_BIN=$<TARGET_FILE:harmodt>;OMP_NUM_THREADS=2;OMP_WAIT_POLICY=PASSIVE"
          DISCOVERY_TIMEOUT 60)
      endif()
    endif()
  endforeach()
  if(HARMODT_BUILD_PYTHON)  # the Python tests (pytest), one ctest entry per file
    file(GLOB py_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/tests/test_*.py)
    foreach(t ${py_tests})
      get_filename_component(name ${t} NAME_WE)
      add_test(NAME python.${name} COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
      set_tests_properties(python.${name} PROPERTIES
        ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OMP_NUM_THREADS=2;OMP_WAIT_POLICY=PASSIVE")
    endforeach()
  endif()
endif()

if(HARMODT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*_bench.cc)
  foreach(src ${bench_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE ${HARMODT_WARNINGS})
    target_link_libraries(${name} PRIVATE harmodt_nn benchmark::benchmark)
    target_precompile_headers(${name} REUSE_FROM harmodt_nn)
  endforeach()
endif()
