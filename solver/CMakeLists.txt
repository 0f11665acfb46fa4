# The integrator, time step, boundary conditions, energy ledger, stiffness assembly.
file(GLOB LDEM_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ldem_solver STATIC ${LDEM_SOLVER_SOURCES})
target_link_libraries(ldem_solver PUBLIC ldem_network ldem_constitutive Eigen3::Eigen ldem_cholmod
                      OpenMP::OpenMP_CXX PRIVATE ldem_warnings)
# The particle step calls std::sqrt per bond and per contact: without errno, each one is a bare
# square-root instruction (2 or 4 at once in the bond loop's lanes) instead of one behind a
# domain check.  The square root is correctly rounded either way: the same results.
# -Wno-psabi: the bond loop passes 32-byte lane vectors between inline functions of this file
# only, compiled for AVX (bond_slab_avx); no such value crosses a call to another file.
set_source_files_properties(particle_dynamics.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-Wno-psabi")
