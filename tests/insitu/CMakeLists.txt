# In-situ output (issue 17): the streaming writer's C API from C, C++ and Fortran, and the
# capture interposer under an unmodified heat-equation program; every .brick compared byte
# for byte with brick-convert of the same raw dump (insitu_test.sh).
add_executable(heat_sim heat_sim.c)
target_link_libraries(heat_sim PRIVATE m Threads::Threads)
add_executable(stream_api_c stream_api_c.c)
target_link_libraries(stream_api_c PRIVATE brickfmt m)
add_executable(stream_api_cpp stream_api_cpp.cpp)
target_link_libraries(stream_api_cpp PRIVATE brickfmt)
target_compile_options(stream_api_cpp PRIVATE ${BRICKFMT_WARNINGS})

# Fortran (Debian's gfortran, from scripts/setup.sh) through the installed module source.
set(insitu_fortran none)
include(CheckLanguage)
check_language(Fortran)
if(CMAKE_Fortran_COMPILER AND NOT BRICKFMT_SANITIZE)
  enable_language(Fortran)
  add_executable(stream_api_f ${PROJECT_SOURCE_DIR}/libbrickfmt/include/brickfmt/brickfmt_stream.f90 stream_api_f.f90)
  target_link_libraries(stream_api_f PRIVATE brickfmt)
  set(insitu_fortran $<TARGET_FILE:stream_api_f>)
endif()

add_test(NAME insitu_stream_api COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/insitu_test.sh api
         $<TARGET_FILE:brick-convert> $<TARGET_FILE:brick-inspect> $<TARGET_FILE:stream_api_c>
         $<TARGET_FILE:stream_api_cpp> ${insitu_fortran})

# The interposer is not tested in sanitizer builds: their runtime must come first in the
# process and intercepts the same functions, so a preloaded library cannot stand in front.
if(NOT BRICKFMT_SANITIZE)
  # The same simulation statically linked: brick-capture must refuse it.
  include(CheckCSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -static)
  check_c_source_compiles("int main(void) { return 0; }" BRICKFMT_HAVE_STATIC_LIBC)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  set(insitu_static none)
  if(BRICKFMT_HAVE_STATIC_LIBC)
    add_executable(heat_sim_static heat_sim.c)
    target_link_libraries(heat_sim_static PRIVATE m Threads::Threads)
    target_link_options(heat_sim_static PRIVATE -static)
    set(insitu_static $<TARGET_FILE:heat_sim_static>)
  endif()
  add_test(NAME insitu_capture COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/insitu_test.sh capture
           $<TARGET_FILE:brick-convert> $<TARGET_FILE:brick-inspect> $<TARGET_FILE:brick-view>
           $<TARGET_FILE:brick-capture> $<TARGET_FILE:brick_capture> $<TARGET_FILE:heat_sim> ${insitu_static}
           $<TARGET_FILE:stream_api_cpp> ${insitu_fortran})
endif()
