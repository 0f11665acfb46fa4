# Benchmarks: programs, not tests.  They print measured ratios.
file(GLOB LDEM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${LDEM_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ldem_driver OpenMP::OpenMP_CXX fmt::fmt ldem_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
endforeach()
