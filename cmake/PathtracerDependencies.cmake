# What the reference path tracer's scene loaders and image files need (Debian packages),
# for examples/ and for the scene fuzzer, which builds the loaders itself.
find_package(Threads REQUIRED)
find_package(tinyexr CONFIG REQUIRED)
find_package(tinyxml2 CONFIG REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
find_library(RLPG_STB_LIBRARY stb REQUIRED)
find_path(RLPG_STB_INCLUDE_DIR stb/stb_image_write.h REQUIRED)
set(RLPG_PATHTRACER_LIBRARIES Threads::Threads tinyexr::tinyexr tinyxml2::tinyxml2
    tinyobjloader::tinyobjloader ZLIB::ZLIB ${RLPG_STB_LIBRARY})
