# Finds only the OpenCV modules the vision adapter uses, from Debian's
# per-module -dev packages (libopencv-core-dev, -imgproc-dev, -imgcodecs-dev,
# -videoio-dev, -calib3d-dev). Debian ships OpenCVConfig.cmake only in the
# meta package libopencv-dev, which pulls in every module (dnn, viz, contrib
# and their dependencies, hundreds of MB), so the modules are found here.
#
#   find_package(BoptOpenCV REQUIRED COMPONENTS core imgproc ...)
# defines an imported target BoptOpenCV::<module> per component.

find_path(BoptOpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
set(BoptOpenCV_VERSION "")
if(BoptOpenCV_INCLUDE_DIR AND EXISTS "${BoptOpenCV_INCLUDE_DIR}/opencv2/core/version.hpp")
  file(STRINGS "${BoptOpenCV_INCLUDE_DIR}/opencv2/core/version.hpp" _bopt_cv_version_lines
       REGEX "#define CV_VERSION_(MAJOR|MINOR|REVISION) ")
  foreach(_part MAJOR MINOR REVISION)
    string(REGEX REPLACE ".*CV_VERSION_${_part} +([0-9]+).*" "\\1" _bopt_cv_${_part}
           "${_bopt_cv_version_lines}")
  endforeach()
  set(BoptOpenCV_VERSION "${_bopt_cv_MAJOR}.${_bopt_cv_MINOR}.${_bopt_cv_REVISION}")
endif()

set(_bopt_cv_missing "")
foreach(_module IN LISTS BoptOpenCV_FIND_COMPONENTS)
  find_library(BoptOpenCV_${_module}_LIBRARY opencv_${_module})
  if(BoptOpenCV_${_module}_LIBRARY AND BoptOpenCV_INCLUDE_DIR)
    set(BoptOpenCV_${_module}_FOUND TRUE)
    if(NOT TARGET BoptOpenCV::${_module})
      add_library(BoptOpenCV::${_module} UNKNOWN IMPORTED)
      set_target_properties(BoptOpenCV::${_module} PROPERTIES
        IMPORTED_LOCATION "${BoptOpenCV_${_module}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${BoptOpenCV_INCLUDE_DIR}")
    endif()
  else()
    set(BoptOpenCV_${_module}_FOUND FALSE)
    list(APPEND _bopt_cv_missing "libopencv-${_module}-dev")
  endif()
endforeach()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(BoptOpenCV
  REQUIRED_VARS BoptOpenCV_INCLUDE_DIR
  VERSION_VAR BoptOpenCV_VERSION
  HANDLE_COMPONENTS
  REASON_FAILURE_MESSAGE "install ${_bopt_cv_missing} (scripts/setup.sh lists the packages)")
