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
# SIMD kernels: each is a pair of translation units with the same signature, src/*/*_scalar.c
# and src/*/*_avx512.c, of which one is built. auto takes AVX-512 when the build targets a CPU
# with AVX-512 F, VL, BW and BMI2 (SEGFLUX_NATIVE on, no sanitizer); avx512 forces it (with
# the instruction-set flags on those files: for compile checks on other CPUs, where it would
# not run).
set(SEGFLUX_SIMD "auto" CACHE STRING "SIMD kernels: auto, scalar or avx512")
set_property(CACHE SEGFLUX_SIMD PROPERTY STRINGS auto scalar avx512)
set(SEGFLUX_SIMD_USED ${SEGFLUX_SIMD})
if(SEGFLUX_SIMD STREQUAL "auto")
  set(SEGFLUX_SIMD_USED scalar)
  if(SEGFLUX_NATIVE AND NOT SEGFLUX_SANITIZE)
    include(CheckCSourceCompiles)
    set(CMAKE_REQUIRED_FLAGS "-march=native")
    check_c_source_compiles("
#if !(defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) && defined(__BMI2__))
#error no AVX-512
#endif
int main(void) { return 0; }" SEGFLUX_NATIVE_HAS_AVX512)
    unset(CMAKE_REQUIRED_FLAGS)
    if(SEGFLUX_NATIVE_HAS_AVX512)
      set(SEGFLUX_SIMD_USED avx512)
    endif()
  endif()
elseif(NOT SEGFLUX_SIMD MATCHES "^(scalar|avx512)$")
  message(FATAL_ERROR "SEGFLUX_SIMD must be auto, scalar or avx512, got '${SEGFLUX_SIMD}'")
endif()
list(FILTER SEGFLUX_LIB_SOURCES EXCLUDE REGEX ".*_(scalar|avx512)\\.c$")
file(GLOB SEGFLUX_SIMD_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*/*_${SEGFLUX_SIMD_USED}.c)
list(APPEND SEGFLUX_LIB_SOURCES ${SEGFLUX_SIMD_SOURCES})
if(SEGFLUX_SIMD_USED STREQUAL "avx512")
  set_source_files_properties(${SEGFLUX_SIMD_SOURCES} PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512vl;-mavx512bw;-mbmi2")
endif()
message(STATUS "segflux SIMD kernels: ${SEGFLUX_SIMD_USED}")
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
