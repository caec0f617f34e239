# Sanitizers for the whole build: MNEMO_SANITIZE=address (or ON) builds with AddressSanitizer +
# UndefinedBehaviorSanitizer (the `asan` preset), MNEMO_SANITIZE=thread with ThreadSanitizer (the
# `tsan` preset). UBSan is made fatal so that a finding fails the test that triggered it.
set(MNEMO_SANITIZE OFF CACHE STRING "OFF, address (ASan + UBSan; ON means the same) or thread (TSan)")
set_property(CACHE MNEMO_SANITIZE PROPERTY STRINGS OFF ON address thread)
if(MNEMO_SANITIZE STREQUAL "ON" OR MNEMO_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Executables not position-independent: the instrumented `mnemo` has 1.8 million relative
  # relocations (43 MB of .rela.dyn) to apply at every start, and the CLI tests start it hundreds
  # of times; -no-pie takes a start from ~0.48 s to ~0.30 s.
  add_link_options($<$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>:-no-pie>)
elseif(MNEMO_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT MNEMO_SANITIZE STREQUAL "OFF")
  message(FATAL_ERROR "MNEMO_SANITIZE must be OFF, ON, address or thread (got ${MNEMO_SANITIZE})")
endif()
