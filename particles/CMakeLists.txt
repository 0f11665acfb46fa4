# The particle-bond front end: packings of spheres/discs, bonds, orientation -> network.
file(GLOB LDEM_PARTICLES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ldem_particles STATIC ${LDEM_PARTICLES_SOURCES})
target_link_libraries(ldem_particles PUBLIC ldem_network ldem_constitutive PRIVATE ldem_warnings)
