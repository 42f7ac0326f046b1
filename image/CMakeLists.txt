# drn::image: the plots' own rasteriser (raster.hpp: shapes, a built-in bitmap font, viridis) and PNG
# encoding with libpng. No OpenCV: its imgcodecs pulls in ~120 shared libraries (GDAL, poppler,
# HDF5, ...), 0.25-0.5 s of every `drn` start on this machine, and even core + imgproc took ~20 ms of a
# 85 ms `drn process` run to load.
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
drn_add_library(image
  SOURCES
    src/png.cpp
    src/raster.cpp
    src/font5x7.cpp
  PRIVATE_DEPS drn::data PNG::PNG ZLIB::ZLIB)
