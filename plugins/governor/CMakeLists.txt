# The closed form, compiled once: linked into the plugin (its reference()) and into the tests,
# directly, as an independent reference.
add_library(governor_closed_form STATIC closed_form.cpp)
target_include_directories(governor_closed_form PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(governor_closed_form PUBLIC Eigen3::Eigen)
set_target_properties(governor_closed_form PROPERTIES POSITION_INDEPENDENT_CODE ON)
spinvar_add_plugin(governor SOURCES plugin.cpp)
target_include_directories(spinvar_plugin_governor PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spinvar_plugin_governor PRIVATE governor_closed_form)
