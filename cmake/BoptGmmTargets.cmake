# Helpers shared by every layer's CMakeLists.txt.

# boptgmm_layer_options(<target>): the project's warning flags.
function(boptgmm_layer_options target)
  # -Wno-restrict: GCC 12 reports false positives inside libstdc++'s string
  # concatenation at -O3 (GCC bug 105329); the warning is noise there.
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wno-restrict)
  if(BOPTGMM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# boptgmm_check_links(<target> ALLOWED <lib>...): fails the configure step when
# <target> links anything outside the allowed list, so a layer cannot quietly
# grow a dependency its rules forbid.
function(boptgmm_check_links target)
  cmake_parse_arguments(ARG "" "" "ALLOWED" ${ARGN})
  foreach(property LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
    get_target_property(libs ${target} ${property})
    if(NOT libs)
      continue()
    endif()
    foreach(lib IN LISTS libs)
      # Generator expressions such as $<LINK_ONLY:...> wrap a name; unwrap it.
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" name "${lib}")
      if(NOT name IN_LIST ARG_ALLOWED)
        message(FATAL_ERROR
          "${target} links '${name}', which its layer may not depend on. "
          "Allowed: ${ARG_ALLOWED}. See docs/architecture.md.")
      endif()
    endforeach()
  endforeach()
endfunction()
