add_subdirectory(common)
add_subdirectory(converter)
add_subdirectory(inspect)
add_subdirectory(rebrick)
