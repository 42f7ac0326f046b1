# The encoder is checked against an independent decoder (OpenCV's imgcodecs, linked by the test only).
drn_add_test(test_image_png SOURCES test_png.cpp LIBS drn::image drn::data drn_opencv::imgcodecs)
# The rasteriser against independent references (OpenCV's rotation and viridis table among them).
drn_add_test(test_image_raster SOURCES test_raster.cpp LIBS drn::image drn::data drn_opencv::imgcodecs drn_opencv::imgproc)
