# settle_add_plugin(NAME SOURCES...): a controller plugin, a shared library libNAME.so that
# a scenario loads with controller.kind = "plugin" (docs/plugins.md). It links settle's
# models library (its declarations: ParamSpec, ParamValues, Controller) and must hold
# exactly one SETTLE_PLUGIN(...) line.
function(settle_add_plugin name)
  add_library(${name} MODULE ${ARGN})
  if(TARGET settle::models)
    target_link_libraries(${name} PRIVATE settle::models)
  else()
    target_link_libraries(${name} PRIVATE settle_models)  # inside settle's own build
  endif()
  set_target_properties(${name} PROPERTIES PREFIX "lib" CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON
                                           CXX_VISIBILITY_PRESET hidden)
endfunction()
