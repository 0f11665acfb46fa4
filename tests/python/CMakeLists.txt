# The Python module (python/) and the notebooks (notebooks/), label `python`.  Each runs
# /usr/bin/python3 with build/python first on its path, so it tests this build's module.
set(LDEM_PY_ENV "PYTHONPATH=${PROJECT_BINARY_DIR}/python" ${LDEM_START_ENV})

add_test(NAME python/same_bits_as_ldem_run
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_same_bits.py
                 --ldem $<TARGET_FILE:ldem>)
add_test(NAME python/api
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_api.py --ldem $<TARGET_FILE:ldem>)
set_tests_properties(python/same_bits_as_ldem_run python/api PROPERTIES
                     LABELS python TIMEOUT 300 ENVIRONMENT "${LDEM_PY_ENV}")

# Every notebook executed as CI does (jupyter nbconvert --execute); a cell's error fails it.
find_program(LDEM_JUPYTER jupyter PATHS /usr/bin NO_DEFAULT_PATH)
file(GLOB LDEM_NOTEBOOKS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/notebooks/*.ipynb)
foreach(nb ${LDEM_NOTEBOOKS})
  get_filename_component(name ${nb} NAME_WE)
  if(LDEM_JUPYTER)
    add_test(NAME python/notebook_${name}
             COMMAND ${LDEM_JUPYTER} nbconvert --to notebook --execute
                     --ExecutePreprocessor.timeout=300
                     --output-dir ${CMAKE_CURRENT_BINARY_DIR}/notebooks ${nb}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/notebooks)
  else()
    add_test(NAME python/notebook_${name}
             COMMAND sh -c "echo 'jupyter nbconvert is not installed (scripts/setup.sh installs \
python3-nbconvert, jupyter-nbconvert, python3-ipykernel)' >&2; exit 1")
  endif()
  set_tests_properties(python/notebook_${name} PROPERTIES LABELS python TIMEOUT 300
                       ENVIRONMENT "${LDEM_PY_ENV}")
endforeach()
