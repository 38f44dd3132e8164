cmake_minimum_required(VERSION 3.20)
project(boostdesign VERSION 0.1.0 LANGUAGES C CXX)

option(BOOSTDESIGN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BOOSTDESIGN_BUILD_BENCH "Build the Google Benchmark target" ON)
option(BOOSTDESIGN_WERROR "Treat warnings as errors" OFF)
# Sanitizers for the library, the CLI and the tests, e.g. "address,undefined" (preset
# debug-asan-ubsan). Any finding aborts: no recovery, so a test cannot pass over one.
set(BOOSTDESIGN_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list for our targets (empty: none)")
# libFuzzer targets of the input layer (tests/fuzz/, preset fuzz); needs clang.
option(BOOSTDESIGN_FUZZ "Build the libFuzzer targets (clang)" OFF)
# The solver stack behind dlopen (src/solver_module.hpp, README "Process start"). Sanitizer
# builds link it in instead: GCC 12's LeakSanitizer crashes in its exit scan on the dynamic TLS
# of a dlopen'ed libgfortran/libipopt (glibc 2.36), so there the solvers are ordinary code.
if(BOOSTDESIGN_SANITIZE)
  set(_solver_module_default OFF)
else()
  set(_solver_module_default ON)
endif()
option(BOOSTDESIGN_SOLVER_MODULE "Load Ipopt and NLopt from a dlopen'ed module on the first solve"
  ${_solver_module_default})

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(NLopt 2.7 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

# Warning set for our own targets only (never pushed onto dependencies).
add_library(boostdesign_warnings INTERFACE)
target_compile_options(boostdesign_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  $<$<BOOL:${BOOSTDESIGN_WERROR}>:-Werror>)

file(GLOB BOOSTDESIGN_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
# The solver module (src/solver_module.hpp): Ipopt, NLopt and the code that calls them, a shared
# module the library dlopens on the first solve, so that nothing else maps the solver stack.
set(BOOSTDESIGN_SOLVER_SOURCES ${PROJECT_SOURCE_DIR}/src/lmi_ipopt.cpp ${PROJECT_SOURCE_DIR}/src/lmi_nlopt.cpp
  ${PROJECT_SOURCE_DIR}/src/fast_sliding.cpp ${PROJECT_SOURCE_DIR}/src/solver_module.cpp)
list(REMOVE_ITEM BOOSTDESIGN_SOURCES ${PROJECT_SOURCE_DIR}/src/main.cpp ${BOOSTDESIGN_SOLVER_SOURCES}
  ${PROJECT_SOURCE_DIR}/src/solver_loader.cpp ${PROJECT_SOURCE_DIR}/src/solver_linked.cpp)
# Everything but the solvers, with their entry points: the loader (src/solver_loader.cpp), or
# the solvers themselves with direct calls (src/solver_linked.cpp) when the module is off. The
# module links the core too but never pulls the loader in (nothing the module calls refers to it).
if(BOOSTDESIGN_SOLVER_MODULE)
  add_library(boostdesign_core STATIC ${BOOSTDESIGN_SOURCES} ${PROJECT_SOURCE_DIR}/src/solver_loader.cpp)
else()
  list(REMOVE_ITEM BOOSTDESIGN_SOLVER_SOURCES ${PROJECT_SOURCE_DIR}/src/solver_module.cpp)
  add_library(boostdesign_core STATIC ${BOOSTDESIGN_SOURCES} ${BOOSTDESIGN_SOLVER_SOURCES}
    ${PROJECT_SOURCE_DIR}/src/solver_linked.cpp)
  target_link_libraries(boostdesign_core PRIVATE PkgConfig::IPOPT NLopt::nlopt)
  # The module's own tests skip themselves (tests/test_cli.cpp, tests/test_lmi.cpp).
  target_compile_definitions(boostdesign_core PUBLIC BOOSTDESIGN_SOLVERS_LINKED=1)
endif()
# include/: the public API (README "Library API"); src/: private headers, never installed.
target_include_directories(boostdesign_core PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(boostdesign_core PUBLIC BOOSTDESIGN_VERSION="${PROJECT_VERSION}")
target_link_libraries(boostdesign_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS}
  PRIVATE boostdesign_warnings)
# Eigen's headers trip -Wshadow etc. under some versions: mark them as system headers.
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(boostdesign_core SYSTEM PUBLIC ${_eigen_inc})
set_target_properties(boostdesign_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(BOOSTDESIGN_SANITIZE)
  # PUBLIC: every executable linking the library (CLI, tests, bench) and the module get the runtime.
  target_compile_options(boostdesign_core PUBLIC -fsanitize=${BOOSTDESIGN_SANITIZE}
    -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(boostdesign_core PUBLIC -fsanitize=${BOOSTDESIGN_SANITIZE})
endif()

# The library as its users (CLI, tests, bench) link it: the core, with the module built first.
add_library(boostdesign INTERFACE)
target_link_libraries(boostdesign INTERFACE boostdesign_core)
if(BOOSTDESIGN_SOLVER_MODULE)
  # It holds its own copy of the core code it calls (the same objects, so the same numbers) and
  # exports one symbol (src/solver_module.map), so nothing of it can interpose on the program.
  add_library(boostdesign_solvers MODULE ${BOOSTDESIGN_SOLVER_SOURCES})
  target_include_directories(boostdesign_solvers PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(boostdesign_solvers PRIVATE boostdesign_core PkgConfig::IPOPT NLopt::nlopt boostdesign_warnings)
  # -z now: the module's own symbols are bound when it is loaded (a missing one fails the dlopen, not a
  # solve), while the loader binds the solver stack's internal calls lazily (solver_loader.cpp).
  target_link_options(boostdesign_solvers PRIVATE -Wl,--version-script=${PROJECT_SOURCE_DIR}/src/solver_module.map -Wl,-z,now)
  set_target_properties(boostdesign_solvers PROPERTIES
    LINK_DEPENDS ${PROJECT_SOURCE_DIR}/src/solver_module.map
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  # The loader's last place to look: the build tree (tests and benchmarks run from subdirectories).
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/solver_loader.cpp PROPERTIES COMPILE_DEFINITIONS
    "BOOSTDESIGN_SOLVER_MODULE_BUILD_PATH=\"${PROJECT_BINARY_DIR}/libboostdesign_solvers.so\"")
  add_dependencies(boostdesign boostdesign_solvers)
endif()

add_executable(boostdesign_cli src/main.cpp)
set_target_properties(boostdesign_cli PROPERTIES OUTPUT_NAME boostdesign)
target_link_libraries(boostdesign_cli PRIVATE boostdesign CLI11::CLI11 boostdesign_warnings)
# Process start (README "Process start"): with the solver stack in the module, the shared
# libstdc++'s loading, relocation and initialisation are most of what is left: linked in, the
# CLI starts in about 1.6x a C hello-world's time instead of 2.5x. The module and Ipopt keep the
# shared libstdc++; the values that cross the module's table are the same types built by the
# same compiler and freed by the same malloc. Sanitizer builds, and builds that link the solvers
# in (Ipopt then shares the CLI's process image), keep one shared libstdc++.
if(BOOSTDESIGN_SOLVER_MODULE AND NOT BOOSTDESIGN_SANITIZE)
  target_link_options(boostdesign_cli PRIVATE -static-libstdc++)
endif()
# The CLI is part of the tool, not a library user: like the tests it uses private headers
# (cli_input, interrupt, io).
target_include_directories(boostdesign_cli PRIVATE ${PROJECT_SOURCE_DIR}/src)
# `simulate --plot` runs the plotting script from the source tree it was built from.
target_compile_definitions(boostdesign_cli PRIVATE BOOSTDESIGN_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")

if(BOOSTDESIGN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BOOSTDESIGN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(BOOSTDESIGN_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "boostdesign: Google Benchmark not found, bench/ skipped")
  endif()
endif()

message(STATUS "boostdesign ${PROJECT_VERSION}: build type ${CMAKE_BUILD_TYPE}, "
  "tests ${BOOSTDESIGN_BUILD_TESTS}, bench ${BOOSTDESIGN_BUILD_BENCH}, Werror ${BOOSTDESIGN_WERROR}, "
  "Ipopt ${IPOPT_VERSION}, NLopt ${NLopt_VERSION}, Eigen ${Eigen3_VERSION}, "
  "sanitize '${BOOSTDESIGN_SANITIZE}', fuzz ${BOOSTDESIGN_FUZZ}, solver module ${BOOSTDESIGN_SOLVER_MODULE}")
