# Benchmarks: one program per bench/bench_*.cpp, each linking tessera and the peers (Draco, meshoptimizer,
# OpenCTM, zstd). Built by `make bench` (TESSERA_BUILD_BENCH=ON); peers are dependencies of bench/ only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
# Debian's libdraco-dev ships a CMake config whose imported targets only know the "None" configuration; map every
# build type onto it so draco::draco resolves to libdraco.so in Release/Debug/RelWithDebInfo builds too.
find_package(draco CONFIG QUIET)
if(draco_FOUND AND TARGET draco::draco)
  set_target_properties(draco::draco PROPERTIES
    MAP_IMPORTED_CONFIG_RELEASE "None;"
    MAP_IMPORTED_CONFIG_DEBUG "None;"
    MAP_IMPORTED_CONFIG_RELWITHDEBINFO "None;"
    MAP_IMPORTED_CONFIG_MINSIZEREL "None;")
  set(TESSERA_BENCH_DRACO draco::draco)
else()
  pkg_check_modules(DRACO QUIET IMPORTED_TARGET draco)
  if(DRACO_FOUND)
    set(TESSERA_BENCH_DRACO PkgConfig::DRACO)
  endif()
endif()
if(NOT TESSERA_BENCH_DRACO)
  message(WARNING "bench: Draco not found (install libdraco-dev); bench_codecs runs without it")
endif()
find_package(meshoptimizer CONFIG QUIET)
if(TARGET meshoptimizer::meshoptimizer)
  set(TESSERA_BENCH_MESHOPT meshoptimizer::meshoptimizer)
else()
  find_library(MESHOPT_LIB meshoptimizer REQUIRED)
  set(TESSERA_BENCH_MESHOPT ${MESHOPT_LIB})
endif()
find_library(OPENCTM_LIB openctm REQUIRED)
find_path(OPENCTM_INCLUDE openctm.h REQUIRED)

file(GLOB TESSERA_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${TESSERA_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${TESSERA_WARNINGS})
  target_include_directories(${name} PRIVATE ${OPENCTM_INCLUDE})
  target_link_libraries(${name} PRIVATE tessera_lib PkgConfig::ZSTD ${TESSERA_BENCH_MESHOPT} ${OPENCTM_LIB})
  if(TESSERA_BENCH_DRACO)
    target_link_libraries(${name} PRIVATE ${TESSERA_BENCH_DRACO})
    target_compile_definitions(${name} PRIVATE TESSERA_BENCH_HAVE_DRACO=1)
  endif()
  target_compile_definitions(${name} PRIVATE TESSERA_DATA_DIR="${TESSERA_DATA_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endforeach()
# The geometry priors' trainer (writes src/tessera/codec/geometry_priors.h; docs/format.md §7).
add_executable(train_priors ${CMAKE_CURRENT_SOURCE_DIR}/train_priors.cpp)
target_compile_options(train_priors PRIVATE ${TESSERA_WARNINGS})
target_link_libraries(train_priors PRIVATE tessera_lib)
set_target_properties(train_priors PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
