# libFuzzer harnesses, one per parser (tests/fuzz/README.md). Built only with
# -DENDOGUIDE_FUZZ=ON and clang++; `fuzz_all` builds them all. Two ctests each
# (label fuzz): fuzz.replay.<name> runs every input of corpus/<name> once
# (seeds and fixed crashers), fuzz.run.<name> fuzzes for FUZZ_SECONDS (20)
# from seed 1, at most the number of inputs 20 s covered here on the 2-core
# machine (seen clean): CI repeats that run, a slower machine stops at 20 s.
set(FUZZ_SECONDS 20 CACHE STRING "seconds each fuzz.run.* test fuzzes")
set(harnesses scenario:26000 endoscope_spec:23000 branch_table:42000 mesh:6000 ct_header:27000
              dicom:24000)
add_custom_target(fuzz_all)
foreach(entry ${harnesses})
  string(REPLACE ":" ";" entry ${entry})
  list(GET entry 0 name)
  list(GET entry 1 runs)
  add_executable(fuzz_${name} fuzz_${name}.cc)
  target_link_libraries(fuzz_${name} PRIVATE endoguide_model)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(fuzz_all fuzz_${name})
  foreach(mode replay run)
    add_test(NAME fuzz.${mode}.${name}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${mode} $<TARGET_FILE:fuzz_${name}>
                     ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${FUZZ_SECONDS})
    set_tests_properties(fuzz.${mode}.${name} PROPERTIES LABELS fuzz TIMEOUT 600
                                                         ENVIRONMENT FUZZ_RUNS_DEFAULT=${runs})
  endforeach()
endforeach()
