find_path(CATCH2_INCLUDE_DIR catch2/catch.hpp REQUIRED)
file(GLOB SPINVAR_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
if(SPINVAR_TSAN)
  # The ThreadSanitizer build runs only the [parallel] cases (below): it compiles only the files
  # that have some, the rest would cost CI minutes for nothing.
  set(parallel_sources)
  foreach(src ${SPINVAR_TEST_SOURCES})
    file(STRINGS ${src} parallel_tags REGEX "\\[parallel\\]")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})  # a new tag re-selects
    if(parallel_tags)
      list(APPEND parallel_sources ${src})
    endif()
  endforeach()
  set(SPINVAR_TEST_SOURCES ${parallel_sources})
endif()
add_executable(spinvar_tests main.cpp ${SPINVAR_TEST_SOURCES})
target_include_directories(spinvar_tests PRIVATE ${CATCH2_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
if(SPINVAR_SANITIZE OR SPINVAR_TSAN)
  # The sanitizers' -O1 is for the library, where the tests spend their time; the test files
  # themselves compile in half the time unoptimised, and are checked as thoroughly.
  target_compile_options(spinvar_tests PRIVATE -O0)
endif()
target_link_libraries(spinvar_tests PRIVATE spinvar_core double_pendulum_closed_form governor_closed_form
                      rotating_chain_closed_form)

# Broken plugins for the registry's tests, outside the build's plugins/ folder.
set(SPINVAR_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test_plugins)
foreach(case IN ITEMS 1 2 3 4)
  set(name bad_plugin_${case})
  if(case EQUAL 3)
    set(name broken_check)
  endif()
  add_library(test_plugin_${case} MODULE plugins/bad_plugins.cpp)
  target_link_libraries(test_plugin_${case} PRIVATE spinvar_core)
  target_compile_definitions(test_plugin_${case} PRIVATE SPINVAR_BAD_PLUGIN=${case}
    SPINVAR_PLUGIN_NAME="${name}" SPINVAR_LENGTH_UNIT="$<IF:$<EQUAL:${case},3>,,m>")
  set_target_properties(test_plugin_${case} PROPERTIES OUTPUT_NAME ${name} PREFIX "" SUFFIX ".so"
    LIBRARY_OUTPUT_DIRECTORY ${SPINVAR_TEST_PLUGIN_DIR})
  add_dependencies(spinvar_tests test_plugin_${case})
endforeach()
target_compile_definitions(spinvar_tests PRIVATE
  SPINVAR_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SPINVAR_BINARY_DIR="${CMAKE_BINARY_DIR}"
  SPINVAR_TEST_PLUGIN_DIR="${SPINVAR_TEST_PLUGIN_DIR}")
add_dependencies(spinvar_tests spinvar)
# A shared library without the plugin factory, for the loader's error path.
add_library(spinvar_test_nofactory MODULE nofactory.cpp)
add_dependencies(spinvar_tests spinvar_test_nofactory)
target_compile_definitions(spinvar_tests PRIVATE
  SPINVAR_NOFACTORY_LIBRARY="$<TARGET_FILE:spinvar_test_nofactory>")

# One ctest entry per test file, so that ctest -j spreads them over the cores.
# The sanitizer build leaves out the test cases tagged [slow] (long Monte Carlo runs).
if(SPINVAR_SANITIZE)
  set(SPINVAR_TEST_FILTER "~[slow]")
endif()
if(SPINVAR_TSAN)
  # The ThreadSanitizer build runs what runs on several threads: the cases tagged [parallel].
  # TBB from Debian is not instrumented; tsan.supp names what that hides, and why.
  set(SPINVAR_TSAN_OPTIONS
    "TSAN_OPTIONS=halt_on_error=1 second_deadlock_stack=1 suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp")
  add_test(NAME parallel COMMAND spinvar_tests "[parallel]")
  set_tests_properties(parallel PROPERTIES ENVIRONMENT "SPINVAR_PLUGIN_PATH=;${SPINVAR_TSAN_OPTIONS}")
  # A deliberate race between two bodies must still be reported under those suppressions.
  add_executable(spinvar_tsan_canary tsan_canary.cpp)
  target_link_libraries(spinvar_tsan_canary PRIVATE TBB::tbb)
  add_dependencies(spinvar_tests spinvar_tsan_canary)
  add_test(NAME tsan_canary COMMAND spinvar_tsan_canary)
  set_tests_properties(tsan_canary PROPERTIES ENVIRONMENT "${SPINVAR_TSAN_OPTIONS}"
    PASS_REGULAR_EXPRESSION "ThreadSanitizer: data race")
else()
  foreach(src ${SPINVAR_TEST_SOURCES})
    get_filename_component(stem ${src} NAME_WE)
    string(REGEX REPLACE "^test_" "" tag ${stem})
    add_test(NAME ${tag} COMMAND spinvar_tests "[${tag}]${SPINVAR_TEST_FILTER}")
    set_tests_properties(${tag} PROPERTIES ENVIRONMENT "SPINVAR_PLUGIN_PATH=")
  endforeach()
endif()

# The plugin development kit from outside: install into a scratch prefix, build the guide's
# example (plugins/rotating_chain) against it, load it with the installed spinvar, run a study.
# Release only: the sanitizer build would need the outside plugin sanitized too.
if(NOT SPINVAR_SANITIZE AND NOT SPINVAR_TSAN)
  add_test(NAME out_of_tree COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DBINARY_DIR=${CMAKE_BINARY_DIR}
    -DSCRATCH=${CMAKE_BINARY_DIR}/out_of_tree -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree.cmake)
  set_tests_properties(out_of_tree PROPERTIES ENVIRONMENT "SPINVAR_PLUGIN_PATH=" TIMEOUT 900)
endif()

if(SPINVAR_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/bench.cpp)
    add_executable(spinvar_bench benchmarks/bench.cpp)
    target_link_libraries(spinvar_bench PRIVATE spinvar_core benchmark::benchmark)
    # Ceres' Jet for the scalar comparison: header-only, so only its include path is needed.
    find_path(SPINVAR_CERES_JET_INCLUDE ceres/jet.h)
    if(SPINVAR_CERES_JET_INCLUDE)
      target_include_directories(spinvar_bench SYSTEM PRIVATE ${SPINVAR_CERES_JET_INCLUDE})
      target_compile_definitions(spinvar_bench PRIVATE SPINVAR_HAVE_CERES_JET)
    endif()
    add_dependencies(spinvar_bench spinvar)  # the plugins it loads
  endif()
endif()
