# harmodt: Harmony Multi-Task Decision Transformer in C++ (LibTorch + MuJoCo + HDF5).
# 3.25 policies; 3.18 is enough for HARMODT_CORE_ONLY on machines with an older CMake.
cmake_minimum_required(VERSION 3.18...3.25)
project(harmodt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
option(HARMODT_BUILD_TESTS "Build the GoogleTest suites" ON)
option(HARMODT_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HARMODT_CORE_ONLY "Build only model, masks, run, dist, train and synthetic data (no MuJoCo, HDF5, rendering, CLI); for machines without the Debian packages" OFF)
if(HARMODT_CORE_ONLY)  # harmodt_core and the masks/model/train tests (README "Building for a GPU machine")
  include(${PROJECT_SOURCE_DIR}/cmake/core_only.cmake)
  return()
endif()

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
# model, iql, masks, run, train, eval, collect, sweep, and core's torch_*.cc). Keeping torch out of the
# base library keeps its translation units cheap; harmodt_nn uses a precompiled torch header.
set(HARMODT_BASE_DIRS core envs data report)
set(HARMODT_NN_DIRS model iql masks run dist train eval collect sweep study)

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
target_include_directories(harmodt_base PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>)
target_compile_options(harmodt_base PRIVATE ${HARMODT_WARNINGS})
target_compile_definitions(harmodt_base PUBLIC $<BUILD_INTERFACE:HARMODT_SOURCE_DIR="${PROJECT_SOURCE_DIR}">)  # tests
target_link_libraries(harmodt_base PUBLIC mujoco::mujoco ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES}
  fmt::fmt nlohmann_json::nlohmann_json Threads::Threads OpenMP::OpenMP_CXX PNG::PNG ZLIB::ZLIB ${EGL_LIBRARY} ${OPENGL_LIBRARY})
target_include_directories(harmodt_base PUBLIC ${HDF5_INCLUDE_DIRS})

# harmodt_infer: exported policies (.hdtp) acting without LibTorch, MuJoCo or HDF5 (src/harmodt/infer,
# docs/export.md): the file format, the forward pass on BLAS sgemm, and a C API.
# The attention kernel and harmodt_infer call sgemm_ of the BLAS LibTorch uses (libblas.so.3 -> OpenBLAS).
find_library(HARMODT_BLAS NAMES blas REQUIRED)
file(GLOB infer_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/harmodt/infer/*.cc)
add_library(harmodt_infer STATIC ${infer_sources})
target_include_directories(harmodt_infer PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>)
# Its loops are target clones (core/simd.h) that round like the scalar formula on every CPU.
target_compile_options(harmodt_infer PRIVATE ${HARMODT_WARNINGS} -ffp-contract=off -fno-math-errno -Wno-psabi)
target_link_libraries(harmodt_infer PRIVATE nlohmann_json::nlohmann_json PUBLIC ${HARMODT_BLAS})
set_target_properties(harmodt_infer PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(harmodt_nn STATIC ${nn_sources})
target_include_directories(harmodt_nn PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include>)
target_compile_options(harmodt_nn PRIVATE ${HARMODT_WARNINGS})
target_link_libraries(harmodt_nn PUBLIC harmodt_base harmodt_infer ${TORCH_LIBRARIES} ${HARMODT_BLAS})
target_precompile_headers(harmodt_nn PRIVATE <torch/torch.h>)
# Position-independent, as harmodt_base: the Python module's policy, training and evaluation
# (python/nn_module.cc) link it. The targets that reuse its precompiled header compile with -fPIC
# too (HARMODT_PCH_USER), or GCC refuses the header and parses <torch/torch.h> in every file.
set_target_properties(harmodt_nn PROPERTIES POSITION_INDEPENDENT_CODE ON)
set(HARMODT_PCH_USER -fPIC)
# Hot element kernels: vectorised loops (target_clones) that must round like the scalar formula on
# every CPU (no FMA contraction) and may vectorise sqrt (no errno). Their flags differ from the
# precompiled header's, so they compile without it.
set(HARMODT_KERNEL_SOURCES ${PROJECT_SOURCE_DIR}/src/harmodt/masks/kernels.cc
                           ${PROJECT_SOURCE_DIR}/src/harmodt/model/row_kernels.cc
                           ${PROJECT_SOURCE_DIR}/src/harmodt/model/bf16_gemm.cc
                           ${PROJECT_SOURCE_DIR}/src/harmodt/masks/select.cc)
set_source_files_properties(${HARMODT_KERNEL_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-Wno-psabi" SKIP_PRECOMPILE_HEADERS ON)

# The commit, dirty flag and build type of this build (study/provenance.cc), refreshed at every build.
set(build_info_cc ${CMAKE_BINARY_DIR}/generated/build_info.cc)
add_custom_target(harmodt_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${build_info_cc} -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${build_info_cc})
target_sources(harmodt_nn PRIVATE ${build_info_cc})
set_source_files_properties(${build_info_cc} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
add_dependencies(harmodt_nn harmodt_build_info)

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
target_compile_options(harmodt PRIVATE ${HARMODT_WARNINGS} ${HARMODT_PCH_USER})
target_link_libraries(harmodt PRIVATE harmodt_nn CLI11::CLI11)
target_precompile_headers(harmodt REUSE_FROM harmodt_nn)

# The example program of docs/export.md: an exported policy driving a harmodt environment, with
# harmodt_infer and the environments only (no LibTorch).
# Training timings without Google Benchmark, for machines that lack it (scripts/gpu_check.sh).
add_executable(step_timer ${PROJECT_SOURCE_DIR}/bench/step_timer.cc)
target_compile_options(step_timer PRIVATE ${HARMODT_WARNINGS} ${HARMODT_PCH_USER})
target_link_libraries(step_timer PRIVATE harmodt_nn)
target_precompile_headers(step_timer REUSE_FROM harmodt_nn)

add_executable(drive_policy ${PROJECT_SOURCE_DIR}/examples/drive_policy.cc)
target_compile_options(drive_policy PRIVATE ${HARMODT_WARNINGS})
target_link_libraries(drive_policy PRIVATE harmodt_infer harmodt_base)

# The Python package `harmodt` (python/harmodt/__init__.py, docs/python.md) for Debian's
# /usr/bin/python3 with Debian's pybind11, in build/python/harmodt, used with PYTHONPATH=build/python:
# _core (python/module.cc: environments, datasets, exported policies; harmodt_base and harmodt_infer,
# no LibTorch) and _nn (python/nn_module.cc: run policies, train, evaluate; harmodt_nn), both built
# position-independent.
option(HARMODT_BUILD_PYTHON "Build the harmodt Python package" ON)
if(HARMODT_BUILD_PYTHON)
  if(NOT PYTHON_EXECUTABLE)
    set(PYTHON_EXECUTABLE /usr/bin/python3)  # the python3 first on PATH may be another interpreter
  endif()
  find_package(pybind11 CONFIG REQUIRED)
  set_target_properties(harmodt_base PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set(py_pkg ${CMAKE_BINARY_DIR}/python/harmodt)
  file(GLOB py_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/harmodt/*.py)
  foreach(py_file ${py_sources})  # copied again at build time whenever one changes
    get_filename_component(py_name ${py_file} NAME)
    configure_file(${py_file} ${py_pkg}/${py_name} COPYONLY)
  endforeach()
  pybind11_add_module(harmodt_python MODULE NO_EXTRAS ${PROJECT_SOURCE_DIR}/python/module.cc)  # no LTO
  set_target_properties(harmodt_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${py_pkg})
  target_compile_options(harmodt_python PRIVATE ${HARMODT_WARNINGS})
  target_link_libraries(harmodt_python PRIVATE harmodt_base harmodt_infer)
  pybind11_add_module(harmodt_python_nn MODULE NO_EXTRAS ${PROJECT_SOURCE_DIR}/python/nn_module.cc)
  set_target_properties(harmodt_python_nn PROPERTIES OUTPUT_NAME _nn LIBRARY_OUTPUT_DIRECTORY ${py_pkg})
  target_compile_options(harmodt_python_nn PRIVATE ${HARMODT_WARNINGS})
  target_link_libraries(harmodt_python_nn PRIVATE harmodt_nn)
  target_precompile_headers(harmodt_python_nn REUSE_FROM harmodt_nn)
  # Installed into the interpreter's site directory under the prefix (Debian's dist-packages), so
  # that PYTHONPATH never points into a build tree: PREFIX/lib/python3/dist-packages/harmodt.
  set(HARMODT_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
      "where `cmake --install` puts the Python package, relative to the prefix")
  install(FILES ${py_sources} DESTINATION ${HARMODT_PYTHON_INSTALL_DIR}/harmodt)
  install(TARGETS harmodt_python harmodt_python_nn LIBRARY DESTINATION ${HARMODT_PYTHON_INSTALL_DIR}/harmodt)
endif()

# `cmake --install build --prefix P` installs the headers, the three libraries, the CLI and a
# package config: find_package(harmodt) gives harmodt::base (core, environments, datasets, reports;
# no LibTorch), harmodt::infer (exported policies; BLAS only) and harmodt::nn (model, masks, training,
# evaluation; LibTorch). The config finds each target's dependencies (README "C++ users"); with
# COMPONENTS only those of the components asked for, and it works in a project of LANGUAGES CXX.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set_target_properties(harmodt_base PROPERTIES EXPORT_NAME base)
set_target_properties(harmodt_infer PROPERTIES EXPORT_NAME infer)
set_target_properties(harmodt_nn PROPERTIES EXPORT_NAME nn)
# One export set per component, so find_package(harmodt COMPONENTS infer) reads (and finds the
# dependencies of) harmodt::infer alone (cmake/harmodtConfig.cmake.in).
foreach(component base infer nn)
  install(TARGETS harmodt_${component} EXPORT harmodt-${component}-targets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT harmodt-${component}-targets NAMESPACE harmodt::
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/harmodt)
endforeach()
install(TARGETS harmodt drive_policy RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/src/harmodt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h")
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/harmodtConfig.cmake.in
  ${CMAKE_BINARY_DIR}/harmodtConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/harmodt)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/harmodtConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/harmodtConfig.cmake ${CMAKE_BINARY_DIR}/harmodtConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/harmodt)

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
        target_compile_options(harmodt_${mod}_tests PRIVATE ${HARMODT_WARNINGS} ${HARMODT_PCH_USER})
        target_include_directories(harmodt_${mod}_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # support/
        target_link_libraries(harmodt_${mod}_tests PRIVATE harmodt_nn GTest::gtest_main GTest::gmock)
        target_precompile_headers(harmodt_${mod}_tests REUSE_FROM harmodt_nn)
        # The tests run `harmodt` from HARMODT_BIN and the other programs from the build folder,
        # which is compiled in. gtest_discover_tests passes PROPERTIES on as name/value pairs, so
        # an ENVIRONMENT list keeps only its first entry: HARMODT_BIN is the one entry.
        target_compile_definitions(harmodt_${mod}_tests PRIVATE HARMODT_BUILD_DIR="${CMAKE_BINARY_DIR}")
        gtest_discover_tests(harmodt_${mod}_tests
          WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
          PROPERTIES ENVIRONMENT "HARMODT_BIN=$<TARGET_FILE:harmodt>"
          DISCOVERY_TIMEOUT 60)
      endif()
    endif()
  endforeach()
  # An out-of-tree project (tests/install/consumer) built against the installed package.
  add_test(NAME install.consumer COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR}
    -DSRC=${PROJECT_SOURCE_DIR}/tests/install/consumer "-DPYTHON=$<$<BOOL:${HARMODT_BUILD_PYTHON}>:${PYTHON_EXECUTABLE}>"
    -P ${PROJECT_SOURCE_DIR}/tests/install/consumer_test.cmake)
  set_tests_properties(install.consumer PROPERTIES TIMEOUT 600)
  # The core-only build (cmake/core_only.cmake, for a GPU machine) still configures; it was built in
  # full and its 65 tests run by hand on 2026-12-16 (a full build here costs 16 min at -j1).
  add_test(NAME core_only.configure COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR}
    -B ${CMAKE_BINARY_DIR}/core-only-check -G Ninja -DCMAKE_BUILD_TYPE=Release -DHARMODT_CORE_ONLY=ON)
  set_tests_properties(core_only.configure PROPERTIES TIMEOUT 120)
  add_test(NAME step_timer.smoke COMMAND step_timer --preset tiny --iters 2 --tasks 3 --updates 1)
  set_tests_properties(step_timer.smoke PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "mask_update_N3")
  # harmodt_infer's BLAS fallback (infer/gemm.h: HARMODT_INFER_GEMM=blas, what a CPU without AVX-512
  # runs) against the LibTorch policy and the reference product.
  add_test(NAME infer.blas_kernel COMMAND harmodt_infer_tests
    --gtest_filter=Gemm.*:Infer.MatchesTheLibTorchPolicy:Infer.DroppedRowsAndColumnsActTheSame)
  set_tests_properties(infer.blas_kernel PROPERTIES TIMEOUT 300 ENVIRONMENT "HARMODT_INFER_GEMM=blas")
  if(HARMODT_BUILD_PYTHON)  # the Python tests (pytest), one ctest entry per file
    file(GLOB py_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/tests/test_*.py)
    foreach(t ${py_tests})
      get_filename_component(name ${t} NAME_WE)
      add_test(NAME python.${name} COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
      set_tests_properties(python.${name} PROPERTIES
        ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OMP_NUM_THREADS=2;OMP_WAIT_POLICY=PASSIVE")
    endforeach()
    file(GLOB script_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/tests/test_*.py)  # the scripts'
    foreach(t ${script_tests})
      get_filename_component(name ${t} NAME_WE)
      add_test(NAME scripts.${name} COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
    endforeach()
  endif()
endif()

if(HARMODT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*_bench.cc)
  foreach(src ${bench_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE ${HARMODT_WARNINGS} ${HARMODT_PCH_USER})
    target_link_libraries(${name} PRIVATE harmodt_nn benchmark::benchmark)
    target_precompile_headers(${name} REUSE_FROM harmodt_nn)
  endforeach()
endif()
