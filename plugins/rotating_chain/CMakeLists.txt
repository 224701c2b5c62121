# Builds inside the spinvar tree and, as the worked example of plugins/README.md, on its own
# against an installed spinvar (find_package(spinvar CONFIG REQUIRED)).
if(NOT TARGET spinvar::framework)
  cmake_minimum_required(VERSION 3.25)
  project(rotating_chain LANGUAGES CXX)
  find_package(spinvar CONFIG REQUIRED)
endif()
spinvar_add_plugin(rotating_chain SOURCES plugin.cpp closed_form.cpp)
# The closed form alone, linked into spinvar's tests as an independent reference.
add_library(rotating_chain_closed_form STATIC EXCLUDE_FROM_ALL closed_form.cpp)
target_link_libraries(rotating_chain_closed_form PUBLIC Eigen3::Eigen)
