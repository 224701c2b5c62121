# Builds inside the spinvar tree and, as the worked example of plugins/README.md, on its own
# against an installed spinvar (find_package(spinvar CONFIG REQUIRED)).
if(NOT TARGET spinvar::framework)
  cmake_minimum_required(VERSION 3.25)
  project(rotating_chain LANGUAGES CXX)
  find_package(spinvar CONFIG REQUIRED)
endif()
# The closed form, compiled once: linked into the plugin (its reference()) and into spinvar's
# tests, directly, as an independent reference.
add_library(rotating_chain_closed_form STATIC closed_form.cpp)
target_link_libraries(rotating_chain_closed_form PUBLIC Eigen3::Eigen)
set_target_properties(rotating_chain_closed_form PROPERTIES POSITION_INDEPENDENT_CODE ON)
spinvar_add_plugin(rotating_chain SOURCES plugin.cpp)
target_link_libraries(spinvar_plugin_rotating_chain PRIVATE rotating_chain_closed_form)
