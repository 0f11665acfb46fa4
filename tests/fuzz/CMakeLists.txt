# Mutation fuzzing of the inputs (tests/fuzz/fuzz_inputs.py): ~370 mutated example cases and
# datasets, fixed seed; no signal, traceback or hang, and only documented exit codes (~15 s of
# CPU; 40-70 s wall on the shared 2-core machine at load 20).
# Labelled slow: its children run under a 3 GB address-space limit, which AddressSanitizer's shadow
# memory cannot live with, so it stays out of the sanitizer run.
add_test(NAME fuzz/inputs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_inputs.py $<TARGET_FILE:ldem>
                 --out ${CMAKE_BINARY_DIR}/fuzz_inputs_failures)
set_tests_properties(fuzz/inputs PROPERTIES LABELS slow TIMEOUT 180 ENVIRONMENT "${LDEM_LOOP_ENV}")
