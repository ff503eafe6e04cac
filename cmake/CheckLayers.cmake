# Fails when core/ breaks the layering of ARCHITECTURE.md:
#  - core/ includes nothing from server/, config/, tools/, nor Beast/Asio, SQLite, JSON or CLI libs;
#  - core/A includes core/B only when B is A or one of A's (transitive) layer dependencies.
# Usage: cmake -DSOURCE_DIR=... -DLAYERS_FILE=... -P CheckLayers.cmake
# LAYERS_FILE has one line per layer: "name:dep1,dep2".
cmake_minimum_required(VERSION 3.25)
if(NOT SOURCE_DIR OR NOT LAYERS_FILE)
  message(FATAL_ERROR "CheckLayers.cmake needs -DSOURCE_DIR and -DLAYERS_FILE")
endif()

file(STRINGS "${LAYERS_FILE}" layer_lines)
set(layers "")
foreach(line IN LISTS layer_lines)
  string(REPLACE ":" ";" parts "${line}")
  string(REPLACE "," ";" parts "${parts}")
  list(GET parts 0 name)
  list(REMOVE_AT parts 0)
  list(APPEND layers ${name})
  set(deps_${name} ${parts})
endforeach()

# Transitive closure of each layer's dependencies.
foreach(name IN LISTS layers)
  set(closure ${deps_${name}})
  set(changed TRUE)
  while(changed)
    set(changed FALSE)
    foreach(d IN LISTS closure)
      foreach(dd IN LISTS deps_${d})
        if(NOT dd IN_LIST closure)
          list(APPEND closure ${dd})
          set(changed TRUE)
        endif()
      endforeach()
    endforeach()
  endwhile()
  set(allowed_${name} ${name} ${closure})
endforeach()

set(forbidden_patterns
  "^[ \t]*#[ \t]*include[ \t]*[\"<](server|config|tools)/"
  "^[ \t]*#[ \t]*include[ \t]*<boost/(beast|asio)"
  "^[ \t]*#[ \t]*include[ \t]*<sqlite3\\.h>"
  "^[ \t]*#[ \t]*include[ \t]*<(nlohmann|valijson|CLI)/")

set(violations "")
file(GLOB_RECURSE sources RELATIVE "${SOURCE_DIR}" "${SOURCE_DIR}/core/*.h" "${SOURCE_DIR}/core/*.cc")
foreach(rel IN LISTS sources)
  string(REGEX MATCH "^core/([^/]+)/" _ "${rel}")
  set(layer "${CMAKE_MATCH_1}")
  if(NOT layer IN_LIST layers)
    list(APPEND violations "${rel}: folder core/${layer} is not a layer declared in core/CMakeLists.txt")
    continue()
  endif()
  file(STRINGS "${SOURCE_DIR}/${rel}" includes REGEX "^[ \t]*#[ \t]*include")
  foreach(inc IN LISTS includes)
    foreach(pattern IN LISTS forbidden_patterns)
      if(inc MATCHES "${pattern}")
        list(APPEND violations "${rel}: core/ must not use this: ${inc}")
      endif()
    endforeach()
    if(inc MATCHES "[\"<]core/([^/]+)/")
      set(target_layer "${CMAKE_MATCH_1}")
      if(NOT target_layer IN_LIST allowed_${layer})
        list(APPEND violations
             "${rel}: layer '${layer}' may not include layer '${target_layer}' (allowed: ${allowed_${layer}}): ${inc}")
      endif()
    endif()
  endforeach()
endforeach()

list(LENGTH sources checked)
if(violations)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "layering violations:\n  ${text}")
endif()
message(STATUS "layering ok: ${checked} files in ${layers}")
