find_path(CATCH2_INCLUDE_DIR catch2/catch.hpp REQUIRED)
# The tests mirror the library's stages (tests/<stage>/test_<name>.cpp); shared helpers in support/.
file(GLOB_RECURSE SPINVAR_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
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
# The kernel on Eigen's AutoDiffScalar: the reference engine of the tests and the benchmarks.
add_library(spinvar_reference_kernel STATIC support/reference_kernel.cpp)
if(SPINVAR_SANITIZE)
  # The AutoDiffScalar reference engine's instantiation without UBSan, like the library's
  # autodiff kernels (CMakeLists.txt); the kernel's double instantiation keeps it.
  set_source_files_properties(support/reference_kernel.cpp PROPERTIES
    COMPILE_OPTIONS -fno-sanitize=undefined)
endif()
target_include_directories(spinvar_reference_kernel PRIVATE ${CMAKE_SOURCE_DIR}/framework/src)
target_link_libraries(spinvar_reference_kernel PUBLIC spinvar_core)
add_executable(spinvar_tests support/main.cpp ${SPINVAR_TEST_SOURCES})
# White-box tests: the library's internal headers too; the plugins' closed forms from the root.
target_include_directories(spinvar_tests PRIVATE ${CATCH2_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_SOURCE_DIR}/framework/src ${CMAKE_SOURCE_DIR})
# The external headers every test file parses (Catch2's single header and Eigen are most of a
# test file's compile time at -O0), parsed once. main.cpp defines CATCH_CONFIG_MAIN before its
# include, so it compiles without them.
target_precompile_headers(spinvar_tests PRIVATE <catch2/catch.hpp> <Eigen/Dense>
                          <boost/json.hpp> <cmath> <filesystem> <random> <string> <vector>)
set_source_files_properties(support/main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
if(SPINVAR_SANITIZE OR SPINVAR_TSAN)
  # The sanitizers' -O1 is for the library, where the tests spend their time; the test files
  # themselves compile in half the time unoptimised, and are checked as thoroughly.
  target_compile_options(spinvar_tests PRIVATE -O0)
endif()
target_link_libraries(spinvar_tests PRIVATE spinvar_core spinvar_reference_kernel double_pendulum_closed_form governor_closed_form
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
add_dependencies(spinvar_tests spinvar spinvar_plugins)
# A correct plugin with a bifurcation in 3-D and a small inertia, and one whose derivative sits
# beside a kink (tests/plugins/cardan_rod.cpp, kinked_pendulum.cpp).
foreach(name IN ITEMS cardan_rod kinked_pendulum)
  add_library(test_plugin_${name} MODULE plugins/${name}.cpp)
  target_link_libraries(test_plugin_${name} PRIVATE spinvar_core)
  set_target_properties(test_plugin_${name} PROPERTIES OUTPUT_NAME ${name} PREFIX "" SUFFIX ".so"
    LIBRARY_OUTPUT_DIRECTORY ${SPINVAR_TEST_PLUGIN_DIR})
  add_dependencies(spinvar_tests test_plugin_${name})
endforeach()
# A shared library without the plugin factory, for the loader's error path.
add_library(spinvar_test_nofactory MODULE plugins/nofactory.cpp)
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
    "TSAN_OPTIONS=halt_on_error=1 second_deadlock_stack=1 suppressions=${CMAKE_CURRENT_SOURCE_DIR}/support/tsan.supp")
  add_test(NAME parallel COMMAND spinvar_tests "[parallel]")
  set_tests_properties(parallel PROPERTIES ENVIRONMENT "SPINVAR_PLUGIN_PATH=;${SPINVAR_TSAN_OPTIONS}")
  # A deliberate race between two bodies must still be reported under those suppressions.
  add_executable(spinvar_tsan_canary support/tsan_canary.cpp)
  target_include_directories(spinvar_tsan_canary PRIVATE ${CMAKE_SOURCE_DIR}/framework/src)
  target_link_libraries(spinvar_tsan_canary PRIVATE TBB::tbb)
  add_dependencies(spinvar_tests spinvar_tsan_canary)
  add_test(NAME tsan_canary COMMAND spinvar_tsan_canary)
  set_tests_properties(tsan_canary PROPERTIES ENVIRONMENT "${SPINVAR_TSAN_OPTIONS}"
    PASS_REGULAR_EXPRESSION "ThreadSanitizer: data race")
else()
  foreach(src ${SPINVAR_TEST_SOURCES})
    get_filename_component(stem ${src} NAME_WE)
    string(REGEX REPLACE "^test_" "" tag ${stem})
    if(TEST ${tag})
      # Two stages' files of one name (uncertainty/ and report/test_contributions.cpp) share
      # the tag, and one entry runs both.
      continue()
    endif()
    add_test(NAME ${tag} COMMAND spinvar_tests "[${tag}]${SPINVAR_TEST_FILTER}")
    set_tests_properties(${tag} PROPERTIES ENVIRONMENT "SPINVAR_PLUGIN_PATH=")
  endforeach()
endif()

# The layering of framework/ (framework/layers.txt), and the check's own failures on two small
# trees that break it: an upward include, a kit header reaching outside the kit, a cycle.
add_executable(spinvar_layering layering/check_layering.cpp)
add_dependencies(spinvar_tests spinvar_layering)
add_test(NAME layering COMMAND spinvar_layering ${CMAKE_SOURCE_DIR}/framework)
set(layering_fixtures ${CMAKE_CURRENT_SOURCE_DIR}/layering)
add_test(NAME layering_catches_upward COMMAND spinvar_layering ${layering_fixtures}/upward/framework)
set_tests_properties(layering_catches_upward PROPERTIES PASS_REGULAR_EXPRESSION
  "api.hpp:3: the public header includes the internal header .*api.hpp:4: low includes high .*api.hpp:4: the kit header includes .*framework/src/low/a.cpp:3: low includes high .*4 violations")
add_test(NAME layering_catches_cycle COMMAND spinvar_layering ${layering_fixtures}/cycle/framework)
set_tests_properties(layering_catches_cycle PROPERTIES PASS_REGULAR_EXPRESSION
  "include cycle:\n  low/a -> low/b at framework/src/low/a.hpp:2\n  low/b -> low/a at framework/src/low/b.cpp:3")

# The plugin development kit from outside: install into a scratch prefix, build the guide's
# example (plugins/rotating_chain) against it, load it with the installed spinvar, run a study.
# Release only: the sanitizer build would need the outside plugin sanitized too.
if(NOT SPINVAR_SANITIZE AND NOT SPINVAR_TSAN)
  add_executable(spinvar_csv_agree support/csv_agree.cpp)
  add_dependencies(spinvar_tests spinvar_csv_agree)
  add_test(NAME out_of_tree COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DBINARY_DIR=${CMAKE_BINARY_DIR}
    -DCSV_AGREE=$<TARGET_FILE:spinvar_csv_agree>
    -DSCRATCH=${CMAKE_BINARY_DIR}/out_of_tree -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/support/out_of_tree.cmake)
  set_tests_properties(out_of_tree PROPERTIES ENVIRONMENT "SPINVAR_PLUGIN_PATH=" TIMEOUT 900)
endif()

if(SPINVAR_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    # One source per subject (bench_<subject>.cpp), the shared setup in bench.hpp, the summary
    # against the targets and main() in bench_main.cpp.
    file(GLOB SPINVAR_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/bench_*.cpp)
    add_executable(spinvar_bench ${SPINVAR_BENCH_SOURCES})
    target_link_libraries(spinvar_bench PRIVATE spinvar_core spinvar_reference_kernel benchmark::benchmark)
    target_include_directories(spinvar_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                               ${CMAKE_SOURCE_DIR}/framework/src)
    # Ceres' Jet for the scalar comparison: header-only, so only its include path is needed.
    find_path(SPINVAR_CERES_JET_INCLUDE ceres/jet.h)
    if(SPINVAR_CERES_JET_INCLUDE)
      target_include_directories(spinvar_bench SYSTEM PRIVATE ${SPINVAR_CERES_JET_INCLUDE})
      target_compile_definitions(spinvar_bench PRIVATE SPINVAR_HAVE_CERES_JET)
    endif()
    # The plugins it loads, and the program whose runs it times (bench_study.cpp).
    add_dependencies(spinvar_bench spinvar_plugins spinvar)
  endif()
endif()
