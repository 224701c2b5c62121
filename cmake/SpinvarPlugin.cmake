# spinvar_add_plugin(<name> SOURCES <file>...): a model plugin, a MODULE library named <name>.so
# that `spinvar` loads at run time. Used inside the spinvar tree and, installed, by outside
# projects after find_package(spinvar CONFIG REQUIRED). The plugin is installed into
# <prefix>/lib/spinvar/plugins, where an installed spinvar looks by default.
function(spinvar_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "spinvar_add_plugin(${name}): no SOURCES given")
  endif()
  set(target spinvar_plugin_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE spinvar::framework)
  set_target_properties(${target} PROPERTIES OUTPUT_NAME ${name} PREFIX "" SUFFIX ".so"
                        INSTALL_RPATH "$ORIGIN/../..")
  if(DEFINED SPINVAR_PLUGIN_OUTPUT_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SPINVAR_PLUGIN_OUTPUT_DIR})
  endif()
  if(TARGET spinvar_plugins)
    add_dependencies(spinvar_plugins ${target})
  endif()
  install(TARGETS ${target} LIBRARY DESTINATION lib/spinvar/plugins)
endfunction()
