# Every executable that links mnemo::envs, directly or through another library, sees every built-in
# id (envs/builtin_envs.h). These probes link ONLY through a library that depends on mnemo::envs: a
# static one and an interface one (the two that used to drop self-registering objects at link time).
add_library(mnemo_link_probe_static STATIC probe_library.cc)
target_link_libraries(mnemo_link_probe_static PUBLIC mnemo::envs)
add_library(mnemo_link_probe_interface INTERFACE)
target_link_libraries(mnemo_link_probe_interface INTERFACE mnemo::envs)

foreach(_kind static interface)
  add_executable(link_probe_${_kind} probe_main.cc)
  target_link_libraries(link_probe_${_kind} PRIVATE mnemo_link_probe_${_kind})
  if(_kind STREQUAL "static")
    target_compile_definitions(link_probe_${_kind} PRIVATE MNEMO_PROBE_THROUGH_LIBRARY=1)
  endif()
  add_test(NAME EnvsLink.ProbeThrough_${_kind}_LibraryMakesEveryId COMMAND link_probe_${_kind})
  set_tests_properties(EnvsLink.ProbeThrough_${_kind}_LibraryMakesEveryId PROPERTIES
                       LABELS envs TIMEOUT 120)
endforeach()
