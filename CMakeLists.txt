cmake_minimum_required(VERSION 3.25)
project(tessera VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TESSERA_WERROR "Treat warnings as errors" OFF)
option(TESSERA_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(TESSERA_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TESSERA_BUILD_BENCH "Build bench/ (needs Draco, meshoptimizer, OpenCTM, zstd, Google Benchmark)" OFF)
option(TESSERA_BUILD_FUZZ "Build libFuzzer targets (clang only)" OFF)

set(TESSERA_WARNINGS -Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false -Wrestrict positives inside libstdc++ std::string (GCC bug 105329).
  list(APPEND TESSERA_WARNINGS -Wno-restrict)
endif()
if(TESSERA_WERROR)
  list(APPEND TESSERA_WARNINGS -Werror)
endif()
# Encoder and decoder recompute the same floating-point contexts (e.g. the geometry frame's rotation): no fused
# multiply-add contraction, so every build and target rounds them alike.
add_compile_options(-ffp-contract=off)
if(TESSERA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(TESSERA_BUILD_FUZZ)
  # Instrument the whole library for coverage-guided fuzzing; fuzz/ links the libFuzzer driver.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PNG REQUIRED)

# --- dev corpus: extracted once from Debian's libcgal-demo into <build>/data ---
set(TESSERA_CORPUS bunny00 fandisk mannequin-devil elephant-with-holes bones cheese knot1 horizons mushroom cow camel)
set(TESSERA_DATA_DIR "${CMAKE_BINARY_DIR}/data")
set(CGAL_DATA_TGZ "/usr/share/doc/libcgal-dev/data.tar.gz")
if(NOT EXISTS "${TESSERA_DATA_DIR}/bunny00.off")
  if(EXISTS "${CGAL_DATA_TGZ}")
    file(MAKE_DIRECTORY "${TESSERA_DATA_DIR}")
    set(_members "")
    foreach(m ${TESSERA_CORPUS})
      list(APPEND _members "data/meshes/${m}.off")
    endforeach()
    execute_process(COMMAND tar -xzf "${CGAL_DATA_TGZ}" --strip-components=2 -C "${TESSERA_DATA_DIR}" ${_members}
                    RESULT_VARIABLE _tar_rc)
    if(NOT _tar_rc EQUAL 0)
      message(WARNING "could not extract the dev corpus from ${CGAL_DATA_TGZ}")
    endif()
  else()
    message(WARNING "${CGAL_DATA_TGZ} not found (install libcgal-demo: make deps); corpus tests will be skipped")
  endif()
endif()

# --- the library: every .cpp under src/tessera ---
file(GLOB_RECURSE TESSERA_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/tessera/*.cpp)
add_library(tessera_lib STATIC ${TESSERA_LIB_SOURCES})
target_include_directories(tessera_lib PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_compile_options(tessera_lib PRIVATE ${TESSERA_WARNINGS})
target_link_libraries(tessera_lib PUBLIC Threads::Threads fmt::fmt PNG::PNG)
set_target_properties(tessera_lib PROPERTIES OUTPUT_NAME tessera)

# --- the CLI: one file per subcommand ---
file(GLOB TESSERA_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/tessera/*.cpp)
add_executable(tessera ${TESSERA_APP_SOURCES})
target_compile_options(tessera PRIVATE ${TESSERA_WARNINGS})
target_link_libraries(tessera PRIVATE tessera_lib CLI11::CLI11)
set_target_properties(tessera PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(TESSERA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB TESSERA_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.cpp)
  foreach(src ${TESSERA_TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE ${TESSERA_WARNINGS})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_link_libraries(${name} PRIVATE tessera_lib GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      TESSERA_DATA_DIR="${TESSERA_DATA_DIR}"
      TESSERA_BINARY="$<TARGET_FILE:tessera>"
      TESSERA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    add_dependencies(${name} tessera)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endforeach()
endif()

if(TESSERA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TESSERA_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
