cmake_minimum_required(VERSION 3.25)
project(segflux VERSION 0.1.0 LANGUAGES C)

# Build options (see docs/architecture.md).
option(SEGFLUX_WERROR   "Treat warnings as errors" OFF)
option(SEGFLUX_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SEGFLUX_NATIVE   "Optimise for the build machine (-march=native)" ON)
option(SEGFLUX_OPENMP   "Use OpenMP threads" ON)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_C_FLAGS_RELEASE "-O3 -DNDEBUG")
include(cmake/warnings.cmake)
include(cmake/deps.cmake)

file(GLOB SEGFLUX_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*/*.c)
list(FILTER SEGFLUX_LIB_SOURCES EXCLUDE REGEX ".*/par_mpi\\.c$")
configure_file(include/segflux/version.h.in ${PROJECT_BINARY_DIR}/include/segflux/version.h @ONLY)

add_library(segflux_lib STATIC ${SEGFLUX_LIB_SOURCES})
set_target_properties(segflux_lib PROPERTIES OUTPUT_NAME segflux)
target_include_directories(segflux_lib PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include
                                       PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(segflux_lib PUBLIC segflux_deps)
segflux_warnings(segflux_lib)

file(GLOB SEGFLUX_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/segflux/*.c)
add_executable(segflux ${SEGFLUX_APP_SOURCES})
target_include_directories(segflux PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(segflux PRIVATE segflux_lib)
segflux_warnings(segflux)

enable_testing()
include(cmake/tests.cmake)
