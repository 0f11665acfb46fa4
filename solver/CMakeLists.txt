# The integrator, its force-model interface and the lattice bar model, time step, boundary
# conditions, energy ledger, rotations, stiffness assembly and the quasi-static solver.
file(GLOB LDEM_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ldem_solver STATIC ${LDEM_SOLVER_SOURCES})
# The communicator (communicator.hpp): MPI's, or none in the single-process build.
if(LDEM_WITH_MPI)
  target_sources(ldem_solver PRIVATE mpi/world_mpi.cpp)
  target_link_libraries(ldem_solver PRIVATE MPI::MPI_CXX)
else()
  target_sources(ldem_solver PRIVATE mpi/world_serial.cpp)
endif()
# Eigen and CHOLMOD appear in the headers (stiffness.hpp, cholmod_llt.hpp); OpenMP only inside.
target_link_libraries(ldem_solver PUBLIC ldem_network Eigen3::Eigen ldem_cholmod
                      PRIVATE OpenMP::OpenMP_CXX ldem_warnings)
target_include_directories(ldem_solver PRIVATE ${PROJECT_SOURCE_DIR})
# The rotation update and the bar lanes call std::sqrt per particle or bar (time_step.cpp: per bar,
# once): without errno, each one is a bare square-root instruction (2, 4 or 8 at once in its
# lanes) instead of one behind a domain check.
# The square root is correctly rounded either way: the same results.  -Wno-psabi: lane vectors
# pass between inline functions of this file only, compiled per lane set; none crosses a call to
# another file.
set_source_files_properties(rotation_step.cpp bar_lanes.cpp time_step.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi")
