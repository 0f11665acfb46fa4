# The bonded-particle front end (packings of spheres/discs, bonds, orientation -> network) and
# the bonded-particle force model the integrator drives (bonded_particle_forces.hpp).
file(GLOB LDEM_PARTICLES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ldem_particles STATIC ${LDEM_PARTICLES_SOURCES})
target_link_libraries(ldem_particles PUBLIC ldem_solver PRIVATE OpenMP::OpenMP_CXX ldem_warnings)
# packing_hdf5.cpp: HDF5 packing files (the C API directly, not the io library's wrappers).
target_include_directories(ldem_particles SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(ldem_particles PRIVATE ${HDF5_C_LIBRARIES})
# The bond loop calls std::sqrt per bond and per contact: without errno, each one is a bare
# square-root instruction (2, 4 or 8 at once in the bond loop's lanes) instead of one behind a
# domain check.  The square root is correctly rounded either way: the same results.
# -Wno-psabi: the bond loop passes lane vectors between inline functions of this file only,
# compiled per lane set (bond_slab_avx, bond_slab_avx512); no such value crosses a call to
# another file.
set_source_files_properties(bonded_particle_forces.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-Wno-psabi")
