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
# SIMD kernels: each is a set of translation units with the same signature, src/*/*_scalar.c,
# src/*/*_avx2.c and src/*/*_avx512.c, of which one is built; all give the same bits. auto
# takes AVX2 when the build targets a CPU with AVX2 and BMI2 (SEGFLUX_NATIVE on, no sanitizer),
# AVX-512 CPUs included, else scalar: on an AMD EPYC with AVX-512 (family 26) the AVX2 kernels
# (per-lane loads, the hand-written 4-contact law) ran the bench heap 1.2-1.3x and the 100k
# chute 1.22x faster than the AVX-512 ones (hardware gathers, GCC's vectorised law); see
# bench/README.md, session 12. avx512 stays available on request; avx2 or avx512 forces one
# (with the instruction-set flags on those files: for compile checks on other CPUs, where it
# would not run). The kernels are compiled with -ffp-contract=off: the vector and scalar
# versions must round every product and sum alike, which an FMA (-march=native enables it;
# only an ISO -std keeps GCC from contracting, and Clang contracts by default) would break.
set(SEGFLUX_SIMD "auto" CACHE STRING "SIMD kernels: auto, scalar, avx2 or avx512")
set_property(CACHE SEGFLUX_SIMD PROPERTY STRINGS auto scalar avx2 avx512)
set(SEGFLUX_SIMD_USED ${SEGFLUX_SIMD})
if(SEGFLUX_SIMD STREQUAL "auto")
  set(SEGFLUX_SIMD_USED scalar)
  if(SEGFLUX_NATIVE AND NOT SEGFLUX_SANITIZE)
    include(CheckCSourceCompiles)
    set(CMAKE_REQUIRED_FLAGS "-march=native")
    check_c_source_compiles("
#if !(defined(__AVX2__) && defined(__BMI2__))
#error no AVX2
#endif
int main(void) { return 0; }" SEGFLUX_NATIVE_HAS_AVX2)
    unset(CMAKE_REQUIRED_FLAGS)
    if(SEGFLUX_NATIVE_HAS_AVX2)
      set(SEGFLUX_SIMD_USED avx2)
    endif()
  endif()
elseif(NOT SEGFLUX_SIMD MATCHES "^(scalar|avx2|avx512)$")
  message(FATAL_ERROR "SEGFLUX_SIMD must be auto, scalar, avx2 or avx512, got '${SEGFLUX_SIMD}'")
endif()
list(FILTER SEGFLUX_LIB_SOURCES EXCLUDE REGEX ".*_(scalar|avx2|avx512)\\.c$")
file(GLOB SEGFLUX_SIMD_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*/*_${SEGFLUX_SIMD_USED}.c)
list(APPEND SEGFLUX_LIB_SOURCES ${SEGFLUX_SIMD_SOURCES})
set(SEGFLUX_SIMD_FLAGS "-ffp-contract=off")
if(SEGFLUX_SIMD_USED STREQUAL "avx512")
  list(APPEND SEGFLUX_SIMD_FLAGS -mavx512f -mavx512vl -mavx512bw -mbmi2)
elseif(SEGFLUX_SIMD_USED STREQUAL "avx2")
  list(APPEND SEGFLUX_SIMD_FLAGS -mavx2 -mbmi2)
endif()
set_source_files_properties(${SEGFLUX_SIMD_SOURCES} PROPERTIES COMPILE_OPTIONS "${SEGFLUX_SIMD_FLAGS}")
message(STATUS "segflux SIMD kernels: ${SEGFLUX_SIMD_USED}")
# The kick-drift's block loop (src/dem/integrate.c) selects between a particle's old and new
# values instead of branching on its fixed flag; GCC if-converts those selects, and so
# vectorises the loop, only without trapping math. IEEE results are unchanged (no trap is ever
# enabled here); only the floating-point exception flags could differ.
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/dem/integrate.c PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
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
# the demo report finds the committed scale-study table in the source tree (apps/segflux/report_scale.c)
target_compile_definitions(segflux PRIVATE SEGFLUX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(segflux PRIVATE segflux_lib)
segflux_warnings(segflux)

enable_testing()
include(cmake/tests.cmake)
