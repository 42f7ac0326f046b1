# Imported targets drn_opencv::<module> for the OpenCV modules drn uses, found from Debian's
# per-module packages (libopencv-<module>-dev). Those packages ship headers and libraries but no
# CMake config (only the 190-package libopencv-dev meta package does), so we find them directly.
find_path(DRN_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs ml)
  find_library(DRN_OPENCV_${module}_LIBRARY NAMES opencv_${module} REQUIRED)
  if(NOT TARGET drn_opencv::${module})
    add_library(drn_opencv::${module} UNKNOWN IMPORTED)
    set_target_properties(drn_opencv::${module} PROPERTIES
      IMPORTED_LOCATION ${DRN_OPENCV_${module}_LIBRARY}
      INTERFACE_INCLUDE_DIRECTORIES ${DRN_OPENCV_INCLUDE_DIR})
  endif()
endforeach()
set_property(TARGET drn_opencv::imgproc PROPERTY INTERFACE_LINK_LIBRARIES drn_opencv::core)
set_property(TARGET drn_opencv::imgcodecs PROPERTY INTERFACE_LINK_LIBRARIES drn_opencv::imgproc)
set_property(TARGET drn_opencv::ml PROPERTY INTERFACE_LINK_LIBRARIES drn_opencv::core)
