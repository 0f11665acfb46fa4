# One Catch2 executable per source folder; every TEST_CASE is a ctest of its own.
# Shell tests (tests/post/*.sh) run the Python post-processing.
# Tiers: the label "quick" marks the unit and conformance tests (`scripts/test.sh --quick`, under
# 2 minutes on 2 cores); "slow" the validation runs and the loop's self-tests; `scripts/test.sh`
# runs every test. A new test that belongs to the quick tier says so with LABELS quick.
find_package(Catch2 2 REQUIRED)
include(Catch)
add_library(ldem_catch_main OBJECT catch_main.cpp)
target_link_libraries(ldem_catch_main PUBLIC Catch2::Catch2)

# The environment of every test that starts ldem: the two variables ldem sets for itself when they
# are unset, by executing itself once more (app/main.cpp: passive OpenMP waits, which a 2-thread
# test on a loaded 2-core machine needs, and malloc's huge pages). Given here, they spare each ldem
# process that second start, about half of its start-up (16 of 35 ms measured), which the loop's
# thousands of short runs pay many times. They change no result.
set(LDEM_START_ENV "OMP_WAIT_POLICY=passive" "GLIBC_TUNABLES=glibc.malloc.hugetlb=1")
# The Python package of the loop (loop/ldemloop: the dataset loader, the kinds, the loop, the closed
# forms of the ladder) for the Python tests: on their module path through the environment, as
# scripts/setup.sh's ldemloop.pth puts it for a user.
set(LDEM_LOOP_ENV PYTHONPATH=${PROJECT_SOURCE_DIR}/loop ${LDEM_START_ENV})

foreach(area constitutive network lattice solver fracture io app particles)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  if(sources)
    add_executable(test_${area} ${sources} $<TARGET_OBJECTS:ldem_catch_main>)
    target_link_libraries(test_${area} PRIVATE ldem_driver ldem_cholmod Catch2::Catch2 fmt::fmt
                          OpenMP::OpenMP_CXX ldem_warnings)
    target_include_directories(test_${area} PRIVATE ${PROJECT_SOURCE_DIR})
    target_include_directories(test_${area} SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
    target_link_libraries(test_${area} PRIVATE ${HDF5_C_LIBRARIES})
    target_compile_definitions(test_${area} PRIVATE LDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                               LDEM_BINARY="$<TARGET_FILE:ldem>")
    add_dependencies(test_${area} ldem)
    # Catch tag [slow] becomes the ctest label "slow" (left out of the sanitizer run); every other
    # TEST_CASE is labelled "quick" (the unit and conformance tier, `scripts/test.sh --quick`).
    catch_discover_tests(test_${area} TEST_PREFIX "${area}/" TEST_SPEC "~[slow]"
                         PROPERTIES LABELS quick ENVIRONMENT "${LDEM_START_ENV}")
    catch_discover_tests(test_${area} TEST_PREFIX "${area}/" TEST_SPEC "[slow]"
                         PROPERTIES LABELS slow ENVIRONMENT "${LDEM_START_ENV}")
  endif()
endforeach()
# The bar kernels' bit-identity test at the narrower lane widths too (the default run takes the
# widest this CPU has; lanes.hpp).
foreach(lanes sse2 avx)
  add_test(NAME solver/bar_kernel_lanes_${lanes} COMMAND test_solver "[bar_kernel]")
  set_tests_properties(solver/bar_kernel_lanes_${lanes} PROPERTIES LABELS quick
                       ENVIRONMENT "LDEM_LANES=${lanes};${LDEM_START_ENV}")
endforeach()
if(TARGET test_particles)
  target_link_libraries(test_particles PRIVATE ldem_particles)
endif()

# Same bits at any rank count (docs/parallel.md): only in a build with MPI (LDEM_MPI), label "mpi".
if(LDEM_WITH_MPI)
  add_test(NAME mpi/same_bits_ranks
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/same_bits_ranks.sh $<TARGET_FILE:ldem>
                   ${MPIEXEC_EXECUTABLE} ${CMAKE_BINARY_DIR}/mpi_same_bits_ranks)
  # Not in the quick tier: that tier runs again under the sanitizers, whose leak checker reports
  # OpenMPI's own allocations.
  set_tests_properties(mpi/same_bits_ranks PROPERTIES LABELS mpi TIMEOUT 120
                       ENVIRONMENT "${LDEM_START_ENV}")
  # Checkpoints under MPI: np 2 stopped by SIGTERM, continued at np 3 and on one process, and a
  # single-process checkpoint continued at np 2, all with the uninterrupted run's bits.
  add_test(NAME mpi/restart_ranks
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/restart_ranks.sh $<TARGET_FILE:ldem>
                   ${MPIEXEC_EXECUTABLE} ${CMAKE_BINARY_DIR}/mpi_restart_ranks)
  set_tests_properties(mpi/restart_ranks PROPERTIES LABELS mpi TIMEOUT 120
                       ENVIRONMENT "${LDEM_START_ENV}")
  # Symmetry planes (mirror bars) under MPI: a half plate with two mirror planes at np 1, 2, 3.
  add_test(NAME mpi/mirror_ranks
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mirror_ranks.sh $<TARGET_FILE:ldem>
                   ${MPIEXEC_EXECUTABLE} ${CMAKE_BINARY_DIR}/mpi_mirror_ranks)
  set_tests_properties(mpi/mirror_ranks PROPERTIES LABELS mpi TIMEOUT 120
                       ENVIRONMENT "${LDEM_START_ENV}")
endif()

file(GLOB LDEM_SHELL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/post/*.sh)
foreach(script ${LDEM_SHELL_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME post/${name} COMMAND bash ${script})
  set_tests_properties(post/${name} PROPERTIES LABELS quick ENVIRONMENT "${LDEM_LOOP_ENV}")
endforeach()

# The teaching ladder against theory (cases/01..05): runs each case and prints the table.
add_test(NAME validation/ladder
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/ladder/check_ladder.py
                 $<TARGET_FILE:ldem>)
set_tests_properties(validation/ladder PROPERTIES LABELS slow TIMEOUT 300)

# The ladder's fracture-mechanics rungs (cases/08-10), one ctest each.
add_subdirectory(cases)

# The Zhang-Paulino benchmark, short version (case 1 only): the run completes, its ledger closes,
# and the fracture post-processing reports a branch (run_validation.py prints the comparison).
add_test(NAME validation/zhang_paulino_quick
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/zhang_paulino/run_validation.py
                 $<TARGET_FILE:ldem> --quick --out ${CMAKE_BINARY_DIR}/validation_zhang_paulino_quick)
set_tests_properties(validation/zhang_paulino_quick PROPERTIES LABELS slow TIMEOUT 300)

# Kalthoff-Winkler, short version: the regular lattice and two jittered ones at the case's Lc, run
# to 40 µs (the crack is then 18-20 mm long; the angle over its first 15 mm is that of the full
# 90 µs run to 0.1°): every run completes with its ledger closed, and the median angle at which
# the crack leaves the notch lies in 60-75° (validation/kalthoff_winkler/README.md says why).
add_test(NAME validation/kalthoff_winkler_short
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/kalthoff_winkler/run_validation.py
                 $<TARGET_FILE:ldem> --members 2 --end-time 40 --jobs 2 --check --no-plots
                 --out ${CMAKE_BINARY_DIR}/validation_kalthoff_winkler_short)
set_tests_properties(validation/kalthoff_winkler_short PROPERTIES LABELS slow TIMEOUT 300)

# The quasi-static route against slow explicit loading on the notched beam of cases/06.
add_test(NAME validation/quasi_static_vs_explicit
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/quasi_static/compare_explicit.py
                 $<TARGET_FILE:ldem> --out ${CMAKE_BINARY_DIR}/validation_quasi_static)
set_tests_properties(validation/quasi_static_vs_explicit PROPERTIES LABELS slow TIMEOUT 300)
# Event steps (quasi_static.event_bars) on an L-panel whose post-peak branch equal steps pick by their size: the
# peaks of two final controls 2 % apart agree within 2 % (two ~23 s runs; the four equal-step runs of the
# comparison only without --check).
add_test(NAME validation/quasi_static_event_steps
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/quasi_static/event_steps/run.py
                 $<TARGET_FILE:ldem> --check --out ${CMAKE_BINARY_DIR}/validation_event_steps)
set_tests_properties(validation/quasi_static_event_steps PROPERTIES LABELS slow TIMEOUT 300)

# The refractory tests of the GranOO study (validation/refractory; docs/theory.md §7), tiny version: both failure criteria on
# the Brazilian, compression and three-point bending specimens with R 0.5-2 mm; the ledgers
# close, the stress-criterion runs fail within the run and crack along the loaded axis.
add_test(NAME validation/refractory_tiny
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/refractory/run_study.py --tiny
                 --ldem $<TARGET_FILE:ldem> --out ${CMAKE_BINARY_DIR}/validation_refractory_tiny)
set_tests_properties(validation/refractory_tiny PROPERTIES LABELS slow TIMEOUT 120)

# The 3D route of the same study (run_study.py --dimension 3 --tiny, spheres R 1.5-3 mm): the
# ledgers close to 1%, the stress-criterion runs fail within the run, the Hillerborg disc and
# bar crack along the loaded axis.
add_test(NAME validation/refractory_3d_tiny
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/refractory/run_study.py --tiny
                 --dimension 3 --ldem $<TARGET_FILE:ldem>
                 --out ${CMAKE_BINARY_DIR}/validation_refractory_3d_tiny)
set_tests_properties(validation/refractory_3d_tiny PROPERTIES LABELS slow TIMEOUT 120)

# The 3D calibration (validation/calibration/calibration_3d.json) still holds: its uniaxial
# virtual test at the stored micro parameters gives E and ν within 5% of that study's targets.
add_test(NAME validation/calibration_verify_3d
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/calibration/calibrate.py verify
                 --calibration ${PROJECT_SOURCE_DIR}/validation/calibration/calibration_3d.json
                 --ldem $<TARGET_FILE:ldem> --out ${CMAKE_BINARY_DIR}/validation_calibration_verify_3d)
set_tests_properties(validation/calibration_verify_3d PROPERTIES LABELS slow TIMEOUT 120)

# The exact scaling the calibration's stage 2 relies on (validation/calibration): E_b, σ_b, c × 2
# doubles E and the UCS of the 2D compression virtual test and leaves ν (two runs, ~10 s).
add_test(NAME validation/calibration_scaling
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/calibration/calibrate.py scaling
                 --ldem $<TARGET_FILE:ldem> --out ${CMAKE_BINARY_DIR}/validation_calibration_scaling)
set_tests_properties(validation/calibration_scaling PROPERTIES LABELS slow TIMEOUT 120)

add_subdirectory(fuzz)

# The layering of the C++ sources: no file includes a header of a layer above its own.
add_subdirectory(layering)

# The loop with measured data (loop/): its self-test and dataset runs live in tests/loop.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/loop/CMakeLists.txt)
  add_subdirectory(loop)
endif()

# The notched plate with the lattice and with bonded discs (validation/lattice_vs_particles),
# reduced to the first stress wave (2.5 us, ~10 s): both ledgers close and each front end's wave
# plateau force is within 15% of rho*c*v*W*t.
add_test(NAME validation/lattice_vs_particles
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/lattice_vs_particles/compare.py
                 --ldem $<TARGET_FILE:ldem> --out ${CMAKE_BINARY_DIR}/lattice_vs_particles_tiny
                 --end-time 2.5e-6 --check 0.15 --no-plots)
set_tests_properties(validation/lattice_vs_particles PROPERTIES LABELS slow TIMEOUT 120)

# The loop's blind trials: synthetic data on four builders with one undeclared effect or none;
# every trial validation/loop_blind/README.md records as right must stay right. One ctest per such trial
# (10-40 s each), so that they spread over the cores; the list is run_trials.py's (--list-checked: its
# trials less the two recorded as wrong, which no check reads and which are run by hand).
set(LDEM_LOOP_BLIND ${PROJECT_SOURCE_DIR}/validation/loop_blind/run_trials.py)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${LDEM_LOOP_BLIND})
execute_process(COMMAND ${CMAKE_COMMAND} -E env ${LDEM_LOOP_ENV} /usr/bin/python3 ${LDEM_LOOP_BLIND} --list-checked
                OUTPUT_VARIABLE loop_blind_trials
                RESULT_VARIABLE loop_blind_status)
if(NOT loop_blind_status EQUAL 0)
  message(FATAL_ERROR "${LDEM_LOOP_BLIND} --list-checked failed (${loop_blind_status})")
endif()
string(REPLACE "\n" ";" loop_blind_trials "${loop_blind_trials}")
foreach(trial ${loop_blind_trials})
  string(REPLACE ":" "/" trial_name "${trial}")
  add_test(NAME validation/loop_blind/${trial_name}
           COMMAND /usr/bin/python3 ${LDEM_LOOP_BLIND} $<TARGET_FILE:ldem> --check --only ${trial})
  set_tests_properties(validation/loop_blind/${trial_name} PROPERTIES LABELS slow TIMEOUT 300)
endforeach()

# The impact breakage laboratory of Oladele, Bbosa & Weatherley (2021), tiny version (D = 5.1 mm, four runs): every run hits
# and breaks bonds, the ledger closes to 1% of the launch energy, grade 1 is weaker than grade 0.
add_test(NAME validation/impact_breakage_quick
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/impact_breakage/run_sweep.py
                 $<TARGET_FILE:ldem> --quick --studies cracks,grade
                 --out ${CMAKE_BINARY_DIR}/validation_impact_breakage_quick)
set_tests_properties(validation/impact_breakage_quick PROPERTIES LABELS slow TIMEOUT 300)

# The validation scripts of this folder import ldemloop (its dataset loader, the loop, ldemloop.ldemrun).
get_property(validation_tests DIRECTORY PROPERTY TESTS)
list(FILTER validation_tests INCLUDE REGEX "^validation/")
set_tests_properties(${validation_tests} PROPERTIES ENVIRONMENT "${LDEM_LOOP_ENV}")

add_subdirectory(self_contained)

# The Python module and the notebooks (label python), when the module is built.
if(LDEM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
