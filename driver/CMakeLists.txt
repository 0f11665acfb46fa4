# Assembly and the run loop: case -> front end -> network -> integrator -> observers.
# driver/outputs/ holds one file per output of a run (an observer); outputs.cpp lists them.
file(GLOB LDEM_DRIVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/outputs/*.cpp)
add_library(ldem_driver STATIC ${LDEM_DRIVER_SOURCES})
target_compile_definitions(ldem_driver PRIVATE LDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           LDEM_VERSION="${PROJECT_VERSION}")
target_include_directories(ldem_driver SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(ldem_driver PUBLIC ldem_io ldem_fracture ldem_particles PRIVATE OpenMP::OpenMP_CXX
                      ldem_warnings fmt::fmt
                      nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
