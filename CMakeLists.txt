# blastfield: one build; a library per folder (io, dem, fem, coupling), one executable (app),
# the benchmarks (bench) and the tests (tests).
cmake_minimum_required(VERSION 3.13)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} /usr/share/cmake/deal.II)
set(_build_type ${CMAKE_BUILD_TYPE})
deal_ii_initialize_cached_variables()
set(CMAKE_BUILD_TYPE ${_build_type} CACHE STRING "Build type" FORCE)

project(blastfield CXX C)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(MPI REQUIRED COMPONENTS C)

# The sanitizer build (./blastfield test --asan, in build-asan/): AddressSanitizer and
# UndefinedBehaviorSanitizer on our code (deal.II and MPI stay as Debian built them), -O1.
option(BLASTFIELD_SANITIZE "Build with -fsanitize=address,undefined" OFF)

# Every target of ours: deal.II's flags (Release: -O2) plus -O3 -march=native, because the build
# always runs on the machine that runs it (DESIGN.md: 17 -> 36 M DoF/s per core measured).
function(blastfield_target target)
  deal_ii_setup_target(${target})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-missing-braces)
  if(BLASTFIELD_SANITIZE)
    # vptr checks need every library's type information instrumented: off (deal.II is not).
    target_compile_options(${target} PRIVATE -O1 -g -fno-omit-frame-pointer
                           -fsanitize=address,undefined -fno-sanitize=vptr
                           -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  elseif(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(${target} PRIVATE -O3 -march=native)
  endif()
endfunction()

add_subdirectory(io)
add_subdirectory(dem)
add_subdirectory(fem)
add_subdirectory(coupling)
add_subdirectory(app)
add_subdirectory(bench)

enable_testing()
add_subdirectory(tests)
