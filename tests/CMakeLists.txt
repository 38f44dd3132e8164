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
