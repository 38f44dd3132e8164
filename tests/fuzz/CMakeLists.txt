# libFuzzer targets of the input layer (issue 11): config loading, sweep files, irradiance CSVs,
# shard merging and the unit-string parser. Built with clang by the `fuzz` preset; run by
# scripts/fuzz.sh [seconds] over the seed corpora in corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "BOOSTDESIGN_FUZZ needs clang (libFuzzer): configure with the `fuzz` preset")
endif()
set(_fuzz_flags -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

# Only the input layer and what it calls: the LMI, solver and simulator sources are not needed
# to read inputs, and leaving them out keeps the instrumented build small.
add_library(boostdesign_input_fuzz STATIC
  ${PROJECT_SOURCE_DIR}/src/json_reader.cpp ${PROJECT_SOURCE_DIR}/src/config.cpp
  ${PROJECT_SOURCE_DIR}/src/units.cpp ${PROJECT_SOURCE_DIR}/src/scenario.cpp
  ${PROJECT_SOURCE_DIR}/src/pv.cpp ${PROJECT_SOURCE_DIR}/src/battery.cpp
  ${PROJECT_SOURCE_DIR}/src/sweep_spec.cpp ${PROJECT_SOURCE_DIR}/src/sweep_output.cpp
  ${PROJECT_SOURCE_DIR}/src/io.cpp ${PROJECT_SOURCE_DIR}/src/cli_input.cpp
  ${PROJECT_SOURCE_DIR}/src/model.cpp)
target_include_directories(boostdesign_input_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(boostdesign_input_fuzz PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE boostdesign_warnings)
target_compile_options(boostdesign_input_fuzz PUBLIC ${_fuzz_flags})

add_custom_target(boostdesign_fuzzers)
foreach(target config sweep irradiance merge units)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE boostdesign_input_fuzz boostdesign_warnings)
  # The fuzzers call private entry points (json_reader, units) of the input layer.
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(boostdesign_fuzzers fuzz_${target})
endforeach()
