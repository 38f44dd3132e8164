find_package(GTest REQUIRED)
include(GoogleTest)

# GCC 12 at -O1 with -fsanitize=address reports two false positives, silenced in sanitizer builds
# only, in the files that trigger them (the Release build keeps both warnings):
# -Wmaybe-uninitialized inside libstdc++'s <regex> (std::function in _State), and
# -Wmismatched-new-delete on test_sim_alloc's replaced operator new/delete, which pair malloc
# with free correctly.
if(BOOSTDESIGN_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(test_codegen.cpp test_codegen_compile.cpp PROPERTIES
    COMPILE_OPTIONS -Wno-maybe-uninitialized)
  set_source_files_properties(test_sim_alloc.cpp PROPERTIES COMPILE_OPTIONS -Wno-mismatched-new-delete)
endif()

# One executable per tests/test_*.cpp, all linking the library directly.
file(GLOB BOOSTDESIGN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${BOOSTDESIGN_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE boostdesign GTest::gtest_main boostdesign_warnings)
  # The private headers (src/) too: tests reach the simulator loop, the solvers, the controller
  # and the input layer directly.
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    BOOSTDESIGN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BOOSTDESIGN_CLI="$<TARGET_FILE:boostdesign_cli>"
    BOOSTDESIGN_C_COMPILER="${CMAKE_C_COMPILER}"
    BOOSTDESIGN_CXX_COMPILER="${CMAKE_CXX_COMPILER}")
  add_dependencies(${name} boostdesign_cli)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} DISCOVERY_TIMEOUT 60)
endforeach()

# The public/private header split (README "Library API"): each public header compiles alone in its
# own translation unit with only include/, Eigen and nlohmann-json on the include path, so a public
# header that includes a private one (src/) fails the build. One-line TUs, rebuilt only when a
# header changes. The probe is the control: a private header must not be reachable that way.
file(GLOB BOOSTDESIGN_PUBLIC_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/boostdesign/*.hpp)
set(_header_tus "")
foreach(header ${BOOSTDESIGN_PUBLIC_HEADERS})
  get_filename_component(name ${header} NAME)
  file(CONFIGURE OUTPUT public_headers/${name}.cpp CONTENT "#include \"boostdesign/${name}\"\n")
  list(APPEND _header_tus ${CMAKE_CURRENT_BINARY_DIR}/public_headers/${name}.cpp)
endforeach()
file(CONFIGURE OUTPUT public_headers/private_probe.cpp CONTENT "#include \"sim_loop.hpp\"\n")
add_library(boostdesign_public_headers OBJECT ${_header_tus})
add_library(boostdesign_private_header_probe OBJECT EXCLUDE_FROM_ALL
  ${CMAKE_CURRENT_BINARY_DIR}/public_headers/private_probe.cpp)
foreach(target boostdesign_public_headers boostdesign_private_header_probe)
  # Not the library target: its include directories are what is under test.
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/include)
  target_include_directories(${target} SYSTEM PRIVATE ${_eigen_inc})
  target_link_libraries(${target} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json boostdesign_warnings)
endforeach()
# The same checks as tests, for a test-only run; both drive the build tree, so never together.
add_test(NAME public_headers_standalone
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --config $<CONFIG> --target boostdesign_public_headers)
add_test(NAME public_headers_private_unreachable
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --config $<CONFIG> --target boostdesign_private_header_probe)
set_tests_properties(public_headers_standalone public_headers_private_unreachable PROPERTIES
  RESOURCE_LOCK build_tree)
# Passes only on the compiler's "not found" for the probe's include (gcc and clang wordings).
set_tests_properties(public_headers_private_unreachable PROPERTIES
  PASS_REGULAR_EXPRESSION "sim_loop\\.hpp.*(No such file or directory|file not found)")

# The S1 netlist of bench/ngspice_vs_exact.sh (issue 12): generated from the export, its steps equal
# the simulator's, and 2 ms of it switch as the event-located simulator does (bench/ngspice/).
add_test(NAME ngspice_s1_netlist
  COMMAND ${PROJECT_SOURCE_DIR}/bench/ngspice/check_s1_netlist.sh $<TARGET_FILE:boostdesign_cli>
    ${PROJECT_SOURCE_DIR}/configs/paper.json ${CMAKE_CURRENT_BINARY_DIR}/ngspice_s1_netlist)
set_tests_properties(ngspice_s1_netlist PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
