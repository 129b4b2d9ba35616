# brick-serve: HTTP/1.1 over .brick files, and the virtual web views of them
# (Neuroglancer precomputed, OME-Zarr 0.4) that brick-export writes out.
pkg_check_modules(MICROHTTPD REQUIRED IMPORTED_TARGET libmicrohttpd)

# The views and the HTTP semantics (no sockets): shared by brick-serve,
# brick-export and the tests.
file(GLOB BRICK_WEB_VIEW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/views/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/http/*.cpp)
add_library(brick_web_views STATIC ${BRICK_WEB_VIEW_SOURCES})
target_include_directories(brick_web_views PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brick_web_views PUBLIC brickfmt nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)
target_compile_options(brick_web_views PRIVATE ${BRICKFMT_WARNINGS})

# The server: catalog, router, static root and the libmicrohttpd front.
add_library(brick_serve_core STATIC catalog.cpp router.cpp web_root.cpp http_server.cpp)
target_link_libraries(brick_serve_core PUBLIC brick_web_views PkgConfig::MICROHTTPD)
target_compile_options(brick_serve_core PRIVATE ${BRICKFMT_WARNINGS})
# `--web` without a directory: the installed share/brickfmt/web, else this source tree's web/.
target_compile_definitions(brick_serve_core PRIVATE BRICKFMT_SOURCE_WEB_DIR="${PROJECT_SOURCE_DIR}/web")

add_executable(brick-serve main.cpp)
target_link_libraries(brick-serve PRIVATE brick_serve_core brick_cli CLI11::CLI11)
target_compile_options(brick-serve PRIVATE ${BRICKFMT_WARNINGS})
install(TARGETS brick-serve RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The browser viewer and the reader it imports, with the reader's WebAssembly codecs
# (web/reader/node_modules, from scripts/setup_node.sh), for `brick-serve --web`.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/viewer/ DESTINATION ${CMAKE_INSTALL_DATADIR}/brickfmt/web/viewer
        PATTERN node_modules EXCLUDE PATTERN test EXCLUDE PATTERN bench EXCLUDE PATTERN "package*.json" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/reader/src/ DESTINATION ${CMAKE_INSTALL_DATADIR}/brickfmt/web/reader/src)
foreach(dir hash-wasm/dist numcodecs/dist bzip2-wasm)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/reader/node_modules/${dir}/
          DESTINATION ${CMAKE_INSTALL_DATADIR}/brickfmt/web/reader/node_modules/${dir} OPTIONAL)
endforeach()
