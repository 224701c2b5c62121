find_path(CATCH2_INCLUDE_DIR catch2/catch.hpp REQUIRED)
file(GLOB SPINVAR_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(spinvar_tests main.cpp ${SPINVAR_TEST_SOURCES})
target_include_directories(spinvar_tests PRIVATE ${CATCH2_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spinvar_tests PRIVATE spinvar_core double_pendulum_closed_form governor_closed_form)
target_compile_definitions(spinvar_tests PRIVATE
  SPINVAR_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SPINVAR_BINARY_DIR="${CMAKE_BINARY_DIR}")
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
foreach(src ${SPINVAR_TEST_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^test_" "" tag ${stem})
  add_test(NAME ${tag} COMMAND spinvar_tests "[${tag}]${SPINVAR_TEST_FILTER}")
  set_tests_properties(${tag} PROPERTIES ENVIRONMENT "SPINVAR_PLUGIN_PATH=")
endforeach()

if(SPINVAR_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/bench.cpp)
    add_executable(spinvar_bench benchmarks/bench.cpp)
    target_link_libraries(spinvar_bench PRIVATE spinvar_core benchmark::benchmark)
    add_dependencies(spinvar_bench spinvar)  # the plugins it loads
  endif()
endif()
