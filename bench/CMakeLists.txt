# Benchmarks: programs, not tests.  They print measured ratios.
file(GLOB LDEM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# snapshot_output_bench links a parallel HDF5 instead of ldem's libraries (below).
list(REMOVE_ITEM LDEM_BENCH_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/snapshot_output_bench.cpp)
foreach(src ${LDEM_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ldem_driver OpenMP::OpenMP_CXX fmt::fmt ldem_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
endforeach()

# snapshot_output_bench (README.md): built only in an MPI build that also finds a parallel HDF5
# (Debian: libhdf5-openmpi-dev, beside the serial libhdf5-dev that ldem links).  It links that
# HDF5 alone: a process cannot hold the serial and the parallel library together.  Nothing here
# fails the configure; point LDEM_PHDF5_INCLUDE_DIR and LDEM_PHDF5_LIBRARY at another install.
if(LDEM_WITH_MPI)
  find_path(LDEM_PHDF5_INCLUDE_DIR H5pubconf.h PATHS /usr/include/hdf5/openmpi NO_DEFAULT_PATH)
  find_library(LDEM_PHDF5_LIBRARY hdf5
               PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/hdf5/openmpi NO_DEFAULT_PATH)
  set(LDEM_PHDF5_FOUND OFF)
  if(EXISTS "${LDEM_PHDF5_INCLUDE_DIR}/H5pubconf.h" AND EXISTS "${LDEM_PHDF5_LIBRARY}")
    file(STRINGS ${LDEM_PHDF5_INCLUDE_DIR}/H5pubconf.h LDEM_PHDF5_PARALLEL
         REGEX "^#define H5_HAVE_PARALLEL 1")
    if(LDEM_PHDF5_PARALLEL)
      set(LDEM_PHDF5_FOUND ON)
    endif()
  endif()
  message(STATUS "ldem: snapshot_output_bench (parallel HDF5) ${LDEM_PHDF5_FOUND}")
  if(LDEM_PHDF5_FOUND)
    add_executable(snapshot_output_bench snapshot_output_bench.cpp)
    target_include_directories(snapshot_output_bench SYSTEM PRIVATE ${LDEM_PHDF5_INCLUDE_DIR})
    target_link_libraries(snapshot_output_bench PRIVATE ${LDEM_PHDF5_LIBRARY} MPI::MPI_CXX
                          fmt::fmt ldem_warnings)
  endif()
endif()
