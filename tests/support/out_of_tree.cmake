# ctest's out_of_tree test: what an engineer outside this repository does with the installed kit.
#   cmake -DSOURCE_DIR=.. -DBINARY_DIR=.. -DSCRATCH=.. -DGENERATOR=.. -P out_of_tree.cmake
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${SCRATCH})
set(prefix ${SCRATCH}/prefix)
# 1. Install spinvar into a prefix of its own.
run(${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${prefix})
foreach(f bin/spinvar include/spinvar/model/plugin_api.hpp lib/cmake/spinvar/spinvarConfig.cmake
          lib/spinvar/plugins/double_pendulum.so share/spinvar/models/double_pendulum.json
          share/spinvar/studies/double_pendulum_paper.json)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()

# 2. A copy of the guide's example, configured and built against the installed kit alone.
file(COPY ${SOURCE_DIR}/plugins/rotating_chain DESTINATION ${SCRATCH}/src)
run(${CMAKE_COMMAND} -S ${SCRATCH}/src/rotating_chain -B ${SCRATCH}/build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
run(${CMAKE_COMMAND} --build ${SCRATCH}/build -j2)
if(NOT EXISTS ${SCRATCH}/build/rotating_chain.so)
  message(FATAL_ERROR "the outside build made no rotating_chain.so")
endif()

# 2b. The plugin guide's CMakeLists.txt and plugin.cpp, taken from its code blocks as they
#     stand, built against the installed kit and checked.
file(READ ${SOURCE_DIR}/plugins/README.md guide)
function(code_block lang out)
  string(FIND "${guide}" "```${lang}\n" start)
  if(start EQUAL -1)
    message(FATAL_ERROR "plugins/README.md has no ```${lang} block")
  endif()
  string(LENGTH "```${lang}\n" skip)
  math(EXPR start "${start} + ${skip}")
  string(SUBSTRING "${guide}" ${start} -1 rest)
  string(FIND "${rest}" "```" end)
  string(SUBSTRING "${rest}" 0 ${end} block)
  file(WRITE ${out} "${block}")
endfunction()
code_block(cmake ${SCRATCH}/guide/CMakeLists.txt)
code_block(cpp ${SCRATCH}/guide/plugin.cpp)
run(${CMAKE_COMMAND} -S ${SCRATCH}/guide -B ${SCRATCH}/guide-build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
run(${CMAKE_COMMAND} --build ${SCRATCH}/guide-build -j2)
set(ENV{SPINVAR_PLUGIN_PATH} ${SCRATCH}/guide-build)
run(${prefix}/bin/spinvar check my_pendulum --speed 3)
string(FIND "${last_output}" "all checks passed" at)
if(at EQUAL -1)
  message(FATAL_ERROR "'spinvar check my_pendulum' did not pass:\n${last_output}")
endif()

# 3. The installed spinvar finds its installed plugins by default, and the outside one first
#    through SPINVAR_PLUGIN_PATH.
set(ENV{SPINVAR_PLUGIN_PATH} ${SCRATCH}/build)
run(${prefix}/bin/spinvar plugins)
foreach(expect "${SCRATCH}/build/rotating_chain.so" "${prefix}/lib/spinvar/plugins/double_pendulum.so")
  string(FIND "${last_output}" "${expect}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "'spinvar plugins' does not list ${expect}:\n${last_output}")
  endif()
endforeach()
run(${prefix}/bin/spinvar check rotating_chain --option links=3 --speed 3)

# 4. A study on the outside plugin, with a model file of its own.
file(WRITE ${SCRATCH}/study/chain3.json [=[
{"plugin": "rotating_chain", "options": {"links": 3}, "parameters": {"mass_2": 1.5}}
]=])
file(WRITE ${SCRATCH}/study/study.json [=[
{"study": "chain3", "plugin": "rotating_chain", "model": "chain3.json",
 "speeds": {"from": 0, "to": 4, "count": 9}, "modes": [1, 2],
 "cases": [{"name": "T3", "tolerances": {"length_1": {"relative": 0.03}, "mass_3": {"relative": 0.03}}}],
 "methods": ["first_order", "analytic"]}
]=])
run(${prefix}/bin/spinvar run ${SCRATCH}/study/study.json --out ${SCRATCH}/out --no-plots --quiet)
# Its numbers: the framework's first order through the multibody formulation against the
# plugin's closed form (the analytic method), every speed and mode.
run(${CSV_AGREE} ${SCRATCH}/out/chain3.csv first_order analytic 1e-8 mean)
run(${CSV_AGREE} ${SCRATCH}/out/chain3.csv first_order analytic 1e-6 std)
string(FIND "${last_output}" "18 rows compared" at)
if(at EQUAL -1)
  message(FATAL_ERROR "the study's CSV has not the 9 speeds x 2 modes expected:\n${last_output}")
endif()
message(STATUS "out of tree: built, loaded and ran a study on ${SCRATCH}/build/rotating_chain.so")
