file(GLOB BOOSTDESIGN_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(BOOSTDESIGN_BENCH_SOURCES)
  add_executable(boostdesign_bench ${BOOSTDESIGN_BENCH_SOURCES})
  target_link_libraries(boostdesign_bench PRIVATE boostdesign benchmark::benchmark_main boostdesign_warnings)
  # The tests' fixtures (the paper circuit) serve the benchmarks too, and the private headers
  # (src/): the LMI benchmarks call the solvers directly.
  target_include_directories(boostdesign_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(boostdesign_bench PRIVATE BOOSTDESIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The reference run of bench/ngspice_vs_exact.sh (S1 of the config's design at a short step).
add_executable(boostdesign_s1_reference ${CMAKE_CURRENT_SOURCE_DIR}/ngspice/s1_reference.cpp)
target_link_libraries(boostdesign_s1_reference PRIVATE boostdesign boostdesign_warnings)
