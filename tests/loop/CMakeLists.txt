# The loop of issue 6 (loop/): metric unit tests, the scaling check, the self-test, the CLI's error paths.
set(LOOP_PY /usr/bin/python3)

# Metrics and residual statistics against hand-computed values (no simulation, < 2 s).
add_test(NAME loop/metrics COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_metrics.py)
set_tests_properties(loop/metrics PROPERTIES TIMEOUT 60)

# Unsupported kinds and malformed datasets exit with status 2 and a message (no simulation).
add_test(NAME loop/cli_errors COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_errors.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/cli_errors PROPERTIES TIMEOUT 60)

# Two real quasi-static runs against the scaled reference run (~30 s).
add_test(NAME loop/scaling COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_scaling.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/scaling PROPERTIES LABELS slow TIMEOUT 300)

# The self-test: planted effects in synthetic data made with ldem (minutes).
add_test(NAME loop/selftest COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_selftest.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/selftest PROPERTIES LABELS slow TIMEOUT 1800)
