# Helpers that give every camnav target the same flags, and make the layering of ARCHITECTURE.md
# a property of the build: a core layer can only link (and so include) the layers it names.

set(CAMNAV_WARNING_FLAGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
    -Wcast-align -Woverloaded-virtual -Wconversion -Wsign-conversion
    -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(CAMNAV_WERROR)
  list(APPEND CAMNAV_WARNING_FLAGS -Werror)
endif()

add_library(camnav_flags INTERFACE)
target_compile_options(camnav_flags INTERFACE ${CAMNAV_WARNING_FLAGS})
if(CAMNAV_SANITIZE)
  target_compile_options(camnav_flags INTERFACE -fsanitize=address,undefined
                                                -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(camnav_flags INTERFACE -fsanitize=address,undefined)
  # GCC 12 reports false maybe-uninitialized warnings inside libstdc++ under ASan.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(camnav_flags INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()

# camnav_core_layer(NAME SOURCES ... DEPS layer... [LIBS ...])
# Defines camnav_core_NAME from core/NAME/. DEPS are other core layers; LIBS are third-party
# libraries. Headers are included as "core/NAME/x.h".
function(camnav_core_layer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LIBS" ${ARGN})
  set(target camnav_core_${name})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE camnav_flags)
  foreach(dep IN LISTS ARG_DEPS)
    target_link_libraries(${target} PUBLIC camnav_core_${dep})
  endforeach()
  target_link_libraries(${target} PUBLIC ${ARG_LIBS})
  list(JOIN ARG_DEPS "," deps_text)
  set_property(GLOBAL APPEND PROPERTY CAMNAV_CORE_LAYERS "${name}:${deps_text}")
endfunction()

# camnav_library(NAME SOURCES ... LIBS ...): a library outside core/ (config, server parts).
function(camnav_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE camnav_flags PUBLIC ${ARG_LIBS})
endfunction()

function(camnav_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE camnav_flags ${ARG_LIBS})
endfunction()
