# A project outside the harmodt tree that uses the installed package (tests/install/consumer_test.cmake):
# the environments (harmodt::base) and exported policies (harmodt::infer), without LibTorch.
cmake_minimum_required(VERSION 3.25)
project(harmodt_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(harmodt 0.1 REQUIRED)
foreach(t harmodt::base harmodt::infer harmodt::nn)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "the harmodt package has no target ${t}")
  endif()
endforeach()
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE harmodt::base harmodt::infer)
