# The libFuzzer targets (the `fuzz` preset, RIGIDLIFT_FUZZ; docs/fuzzing.md):
# one per parser, each `fuzz_NAME` in bin/ with its seed corpus in
# tests/fuzz/NAME/corpus and its findings in tests/fuzz/NAME/regressions.
# scripts/fuzz builds and runs them all.
set(rigidlift_fuzz_targets "")
function(rigidlift_add_fuzzer name)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(fuzz_${name} PRIVATE RIGIDLIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(rigidlift_fuzz_targets ${rigidlift_fuzz_targets} fuzz_${name} PARENT_SCOPE)
endfunction()

rigidlift_add_fuzzer(link_datagram rigidlift_firmware)
rigidlift_add_fuzzer(world_wire rigidlift_world_wire)
rigidlift_add_fuzzer(dronecan rigidlift_drivers)
rigidlift_add_fuzzer(console_line rigidlift_console rigidlift_tuning)
rigidlift_add_fuzzer(team_file rigidlift_config)
rigidlift_add_fuzzer(scenario_file rigidlift_sil)
rigidlift_add_fuzzer(log_merge rigidlift_sil_live)

# The encoders' valid messages as seed corpora (run once by hand, the files
# committed: docs/fuzzing.md). No libFuzzer main: an ordinary program.
add_executable(fuzz_make_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE rigidlift_sil)

add_custom_target(fuzz_all DEPENDS ${rigidlift_fuzz_targets})
