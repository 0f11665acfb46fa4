# The loop (loop/): metric unit tests, the scaling check, the self-test, the CLI's error paths.
set(LOOP_PY /usr/bin/python3)

# The package: no import cycle (the import graph of loop/ldemloop), every module imports alone, every registered
# kind has its schema and its FORMAT.md section, and no file of the repository edits sys.path (~3 s of CPU).
add_test(NAME loop/package COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_package.py)
set_tests_properties(loop/package PROPERTIES LABELS quick TIMEOUT 120)

# The dataset loader (ldemloop/dataset.py) on the four shared datasets and their broken copies (~3 s).
add_test(NAME loop/datasets COMMAND ${LOOP_PY} ${PROJECT_SOURCE_DIR}/validation/measured/test_datasets.py)
set_tests_properties(loop/datasets PROPERTIES LABELS quick TIMEOUT 60)

# --event-steps: every curve builder's case gets event_bars = 1 and the tight tolerance, once (no simulation, < 1 s).
add_test(NAME loop/event_steps COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_event_steps.py)
set_tests_properties(loop/event_steps PROPERTIES LABELS quick TIMEOUT 60)

# Metrics and residual statistics against hand-computed values (no simulation, < 2 s).
add_test(NAME loop/metrics COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_metrics.py)
set_tests_properties(loop/metrics PROPERTIES LABELS quick TIMEOUT 60)

# The selection rules and flags on constructed inputs: unidentified or bound-limited candidates not
# selected, an elastic branch stiffer than the model flagged, resolution and unconverged flags, the best
# re-anchored refit kept, one rule for a band (no simulation, ~1 s).
add_test(NAME loop/selection COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_selection.py)
set_tests_properties(loop/selection PROPERTIES TIMEOUT 60)

# The library's new candidates (size_effect, nonlocal_strength, support_friction, rate_dependence planted and
# recovered in the analytic beam of analytic.py; where mixed_mode, notch_width, rate_dependence are offered;
# bearing_width's case; effects.Combined), forward selection (two mechanisms named,
# noise stopped), the unexplained residual's localisation and discrepancy term, the bootstrap's selection
# frequency and tentative flag, the blind trials' judgement and confusion table (no ldem run; 1-5 s each on the
# loaded machine, ~7 s of CPU together).
foreach(name effects_library forward residual uncertainty loop_blind)
  add_test(NAME loop/${name} COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py)
  set_tests_properties(loop/${name} PROPERTIES LABELS quick TIMEOUT 60)
endforeach()

# The lattice side of mixed_mode and notch_width (tests/loop/test_selftest_mixed_notch.py --quick): the notch slot's
# modules and CMOD gauge in the case text and ldem info's module count, the diagonal strength key (no run, ~0.8 s
# of CPU). Its full run (each effect planted in synthetic ldem data and recovered, ~100 runs, ~80 s of CPU) is not a
# ctest: the suite's time budget cannot hold it; run it by hand (loop/README.md gives the command and the figures).
add_test(NAME loop/effects_lattice
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_selftest_mixed_notch.py $<TARGET_FILE:ldem> --quick)
set_tests_properties(loop/effects_lattice PROPERTIES LABELS quick TIMEOUT 60)
# Its --short recovery, one effect a ctest (f_t's window narrowed to 3 l_ch nodes, ramps to twice the peak's CMOD):
# mixed_mode planted in two beams selected with s_d within 0.1, none planted none selected (30 runs, ~5 s of CPU);
# a 2-module slot selected with w within 0.5 module, a zero-width dataset none selected (12 coarse runs, ~16 s).
foreach(effect mixed_mode notch_width)
  add_test(NAME loop/effects_lattice_${effect}
           COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_selftest_mixed_notch.py $<TARGET_FILE:ldem>
                   --short --only ${effect})
  set_tests_properties(loop/effects_lattice_${effect} PROPERTIES LABELS slow TIMEOUT 300)
endforeach()

# One rule for a band without a central column: the mid-band, in one file or two grouped files, for the comparison
# and for the split's pre_peak/post_peak (no simulation, < 1 s).
add_test(NAME loop/band_rule COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_band_rule.py)
set_tests_properties(loop/band_rule PROPERTIES LABELS quick TIMEOUT 60)

# Two materials tested alike in one dataset: the loop on each material's data alone and one report listing them
# (the per-material loop replaced by a recorder: no simulation, < 1 s).
add_test(NAME loop/materials COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_materials.py)
set_tests_properties(loop/materials PROPERTIES LABELS quick TIMEOUT 60)

# The budget: the cost model and --resolution auto by hand, the choice unchanged under simulated load, the stop
# rule on a fake runner, the lattice-error rule of the selection, --budget refused if <= 0 (no simulation, < 2 s).
add_test(NAME loop/budget COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_budget.py)
set_tests_properties(loop/budget PROPERTIES LABELS quick TIMEOUT 60)
# The budget kept by a whole loop: a candidate stopped and reported not finished, the lattice error estimated, the
# same report from runs 8x slower in wall time (three loops on one cache: a few test-lattice runs and two coarse
# ones, ~7 s of CPU).
add_test(NAME loop/budget_loop COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_budget_loop.py $<TARGET_FILE:ldem>)
# Label slow: its small budget is in CPU seconds of a Release ldem; the sanitizer build runs each ldem
# 2-3x longer, so there the budget does not hold even the base fit and the test would measure the build.
set_tests_properties(loop/budget_loop PROPERTIES LABELS slow TIMEOUT 120)

# Unsupported kinds and malformed datasets exit with status 2 and a message (no simulation).
add_test(NAME loop/cli_errors COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_errors.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/cli_errors PROPERTIES LABELS quick TIMEOUT 60)
# Hostile bytes in a dataset (a Latin-1 byte, a NUL or an over-long field in a CSV, a non-UTF-8
# PROVENANCE.md, an experiment.toml nested 10,000 deep) are DatasetErrors, and `ldem loop` exits 2
# without a traceback (< 10 s).
add_test(NAME loop/dataset_inputs COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_dataset_inputs.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/dataset_inputs PROPERTIES LABELS quick TIMEOUT 60)
# A dataset with every property known: nothing to fit, one evaluation (a few small runs, ~2 s).
add_test(NAME loop/nothing_to_fit COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_nothing_to_fit.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/nothing_to_fit PROPERTIES LABELS quick TIMEOUT 120)

# LEFM: the elastic CMOD compliance of the loop's notched beam on its three lattices against Tada's formula
# (three small elastic runs, ~1 s).
add_test(NAME loop/cmod_compliance COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_cmod_compliance.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/cmod_compliance PROPERTIES LABELS quick TIMEOUT 120)

# A notch off midspan: the loader's key and errors, the centred case unchanged byte for byte, and the elastic CMOD
# compliance following the moment at the notch (three small elastic runs, ~1 s).
add_test(NAME loop/notch_offset COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_notch_offset.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/notch_offset PROPERTIES LABELS quick TIMEOUT 120)

# CMOD on a plate: the gauge at the mouth of an edge notch, refused without one, and bounded by physics on a
# single-edge-notched plate in fixed grips (two small elastic runs, ~1 s).
add_test(NAME loop/plate_cmod COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_plate_cmod.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/plate_cmod PROPERTIES LABELS quick TIMEOUT 120)

# Two real quasi-static runs against the scaled reference run (~30 s).
add_test(NAME loop/scaling COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_scaling.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/scaling PROPERTIES LABELS slow TIMEOUT 300)

# The self-test: planted effects in synthetic data made with ldem, one ctest per planted case (no effect,
# each of the five curve effects of the library, and self-weight, outside the library), so that ctest -j
# spreads them over the cores. The cases share one cache of runs (the same beam on the same lattice: the
# runs near the truth are made once, by whichever case needs them first; test_selftest.py's cache is safe
# for several processes). The fixture empties it at the start of every ctest run, so that no run of an
# older ldem binary is reused; a case run alone (ctest -R loop/selftest/grading) starts from an empty cache.
set(LOOP_SELFTEST_WORK ${CMAKE_BINARY_DIR}/loop_selftest)
add_test(NAME loop/selftest/reset_cache COMMAND ${CMAKE_COMMAND} -E rm -rf ${LOOP_SELFTEST_WORK})
set_tests_properties(loop/selftest/reset_cache PROPERTIES LABELS slow FIXTURES_SETUP loop_selftest_cache)
foreach(planted none compliance softening_shape heterogeneity grading poisson self_weight)
  add_test(NAME loop/selftest/${planted}
           COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_selftest.py $<TARGET_FILE:ldem>
                   --only ${planted} --work ${LOOP_SELFTEST_WORK})
  set_tests_properties(loop/selftest/${planted} PROPERTIES LABELS slow TIMEOUT 600
                       FIXTURES_REQUIRED loop_selftest_cache)
endforeach()

# The builders of the plane kinds on synthetic ldem data: the base fit recovers f_t within 2 % and
# malformed copies exit 2 naming the key (14–43 s each on the loaded 2-core machine); uniaxial_compression also
# fits the bars' compressive ratio c with f_t known (UCS within 4 %, ~45 s).
foreach(kind wedge_splitting brazilian_disc uniaxial_tension uniaxial_compression l_shaped_panel
             compact_tension double_cantilever_beam semicircular_bend splitting_cube)
  add_test(NAME loop/kind_${kind}
           COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_kinds.py $<TARGET_FILE:ldem> ${kind})
  set_tests_properties(loop/kind_${kind} PROPERTIES LABELS slow TIMEOUT 300)
endforeach()
# The four-point shear's quick variant (its example's `quick` specimen on the `test` lattice; the example itself runs
# on `coarse`, 7 runs of ~8 s, by hand without --quick): f_t within 2 %, the synthetic crack from the notch tip,
# malformed copies exit 2 (7 loop runs of ~0.3 s, ~6 s wall).
add_test(NAME loop/kind_four_point_shear
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_kinds.py $<TARGET_FILE:ldem> four_point_shear --quick)
set_tests_properties(loop/kind_four_point_shear PROPERTIES LABELS slow TIMEOUT 300)

# The compact tension and DCB builders elastic on their three lattices against Saxena & Hudak's C(T) compliance
# and Kanninen's DCB: more compliant by less than 30 %, converging (six elastic runs, ~40 s).
add_test(NAME loop/kind_compliance
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_kind_compliance.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/kind_compliance PROPERTIES LABELS slow TIMEOUT 300)

# The new builders elastic: the SCB's compliance growth between a/R = 0.2 and 0.5 against the ISRM suggested
# method's K_I (Irwin–Kies), converging; an eccentric notch's CMOD compliance against the beam-theory moment;
# inclined notches cutting exactly the bars they cross; the four-point shear's reactions against statics; a plate
# outline with arcs keeping exactly the modules inside (14 small elastic runs and one ldem info, 2.8 s of CPU).
add_test(NAME loop/kind_elastic COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_kind_elastic.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/kind_elastic PROPERTIES TIMEOUT 120)

# The Nooru-Mohamed builder (kinds/nooru_mohamed.py): the case it writes, both notches cut exactly, its errors
# (load path 4, a held shear force, refused with exit 2), the frames' reactions balancing, the pure-tension
# stiffness within its energy bounds (two elastic runs and one CLI call, 1.7 s).
add_test(NAME loop/kind_nooru_mohamed
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_kind_nooru_mohamed.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/kind_nooru_mohamed PROPERTIES LABELS quick TIMEOUT 60)
# Its synthetic self-test (test_kinds.py, the example on the `test` lattice): f_t recovered within 2 % (-0.013 %,
# 8 runs, 22.7 s of CPU, 27 s wall).
add_test(NAME loop/kind_nooru_mohamed_selftest
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_kinds.py $<TARGET_FILE:ldem> nooru_mohamed)
set_tests_properties(loop/kind_nooru_mohamed_selftest PROPERTIES LABELS slow TIMEOUT 300)

# The plate builder (pmma_crack_path): the case it writes for a synthetic plate, its errors, and the crack
# path read from a real run against the notch (one small run, ~10 s).
add_test(NAME loop/plate COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_plate.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/plate PROPERTIES LABELS slow TIMEOUT 300)

# The dynamic_strength loop: censoring, the rate fit, the folds, one whole loop on a 4 x 8 plate (~20 s).
add_test(NAME loop/strength COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_strength.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/strength PROPERTIES TIMEOUT 120)

# The self-test of the bars' compressive failure (mohr_coulomb), planted in a synthetic Brazilian disc: the one
# kind where the candidate acts (114 s on the loaded 2-core machine).
add_test(NAME loop/selftest_disc COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_selftest_disc.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/selftest_disc PROPERTIES LABELS slow TIMEOUT 600)
# Machine compliance planted on a stress ordinate (the disc's 2P/(πDt)): selected, C recovered in m/N.
add_test(NAME loop/selftest_compliance
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_selftest_compliance.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/selftest_compliance PROPERTIES LABELS slow TIMEOUT 600)

# The executor (ldemloop/executor.py): local processes and a Dask cluster the test starts give the same results in
# task order whatever the completion order, the same first error, and the loop's Runner the same curve (one small
# quasi-static run each; ~2 s of CPU).
add_test(NAME loop/executor COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_executor.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/executor PROPERTIES TIMEOUT 120)
# ldem ensemble (ldemloop/ensemble.py): 3 members of a coarse Zhang-Paulino plate with local processes and on a
# local Dask cluster, byte-identical tables; a member = ldem run with its seed; bad options exit 2 (~6 s of CPU).
add_test(NAME loop/ensemble COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_ensemble.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/ensemble PROPERTIES TIMEOUT 180)

# The load ramp sized again from the base fit when the fitted model peaks within the first increments of the ramp
# sized at the starting values (run._ramp_from_fit): the rule on constructed curves (quick, no run), and a base fit
# of the synthetic beam started at f_t 0.6 MPa for a truth of 3.2 MPa (~70 runs, ~15 s of CPU): resized, f_t and
# G_f within 2 %.
add_test(NAME loop/ramp_from_fit COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_ramp_from_fit.py)
set_tests_properties(loop/ramp_from_fit PROPERTIES LABELS quick TIMEOUT 60)
add_test(NAME loop/ramp_from_fit_loop
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_ramp_from_fit.py --loop $<TARGET_FILE:ldem>)
set_tests_properties(loop/ramp_from_fit_loop PROPERTIES LABELS slow TIMEOUT 300)

# Records of the disc and the splitting cube compared, and their runs driven, up to twice their first drop, not over
# the machine's whole stroke (observe.up_to_first_drop; constructed records, no run, < 1 s).
add_test(NAME loop/first_drop COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_first_drop.py)
set_tests_properties(loop/first_drop PROPERTIES LABELS quick TIMEOUT 60)

# A path-only record (crack paths, no load curve; path_only.py): a synthetic eccentric-notch beam's crack accepted by
# the loader and fitted on the path metric alone; a centred notch and a kind without paths refused (a few small runs).
add_test(NAME loop/path_only COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_path_only.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/path_only PROPERTIES LABELS slow TIMEOUT 120)

# The anchored refit (run._refit_anchored, its walk and its scan over anchors, the candidates' path where runs are
# costly) imposed on the `test` lattice (run_loop candidate_curves="anchored"): a 2-module slot planted in a notched
# beam whose base fit lands two l_ch nodes from the truth recovered (f_t within 2 %, w within 0.25 module, score below
# 0.8x the base's), a zero-width dataset none selected (32 runs, ~11 s of CPU; the walk only, the default).
add_test(NAME loop/anchored_refit
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_anchored_refit.py $<TARGET_FILE:ldem>)
set_tests_properties(loop/anchored_refit PROPERTIES LABELS slow TIMEOUT 300)
# The same path on the mixed_mode pair (a centred and an eccentric notched beam, s_d = 0.707 planted) whose base fit
# lands three l_ch nodes from the truth, past a plateau of the objective over the nodes where the walk alone stops:
# selected with s_d within 0.1 through the scan of anchors; the beams without it none selected (63 runs, ~17 s of CPU).
add_test(NAME loop/anchored_refit_mixed_mode
         COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_anchored_refit.py $<TARGET_FILE:ldem> --case mixed_mode)
set_tests_properties(loop/anchored_refit_mixed_mode PROPERTIES LABELS slow TIMEOUT 300)
# The search over anchors itself (run._anchored_search: walk, scan, the scan's order and its share of the budget) on a
# constructed problem whose objective per node is the mixed_mode pair's (no simulation, < 1 s).
add_test(NAME loop/anchor_search COMMAND ${LOOP_PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_anchor_search.py)
set_tests_properties(loop/anchor_search PROPERTIES LABELS quick TIMEOUT 60)

# Every test of this folder imports the package ldemloop (loop/) through the environment (tests/CMakeLists.txt).
get_property(loop_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${loop_tests} PROPERTIES ENVIRONMENT "${LDEM_LOOP_ENV}")

