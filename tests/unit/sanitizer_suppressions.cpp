// Leaks inside third-party libraries, which LeakSanitizer would otherwise
// report at exit of a sanitizer build (CI runs this binary under ASan/UBSan).
// The fuzz-style importer tests drive these libraries into their error paths on
// purpose, and some of those paths free nothing: NetCDF-C 4.9's nc_open on a
// damaged netCDF-4 file, HDF5 1.10's object headers, OpenImageIO 2.4's error
// strings when libpng longjmps out of a damaged PNG, GDCM 3.0's JPEG-LS codec (Decode
// returns on a damaged codestream before it deletes its copy of the fragments) and its
// bundled libjpeg (libgdcmjpeg8/12/16: a damaged JPEG frame leaves its memory pools). Leaks
// in our own code stay reported: a suppression matches only stacks that pass through
// these libraries (or, for GDCM, that one function). The importer fuzz targets
// (fuzz/CMakeLists.txt) carry the same list. (HDF5's H5LTopen_file_image, which never
// frees its 72-byte callback state with DONT_COPY | DONT_RELEASE, is no longer used: the
// importer opens file images through the core driver itself, hdf5_objects.cpp.)
extern "C" __attribute__((used, visibility("default"))) const char* __lsan_default_suppressions() {
  return "leak:libnetcdf.so\n"
         "leak:libhdf5_serial.so\n"
         "leak:libhdf5.so\n"
         "leak:libOpenImageIO.so\n"
         "leak:libpng16.so\n"
         "leak:gdcm::JPEGLSCodec::Decode\n"
         "leak:libgdcmjpeg\n";
}
