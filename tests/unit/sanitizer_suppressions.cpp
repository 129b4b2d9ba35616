// Leaks inside third-party libraries, which LeakSanitizer would otherwise
// report at exit of a sanitizer build (CI runs this binary under ASan/UBSan).
// The fuzz-style importer tests drive these libraries into their error paths on
// purpose, and some of those paths free nothing: NetCDF-C 4.9's nc_open on a
// damaged netCDF-4 file, HDF5 1.10's object headers, OpenImageIO 2.4's error
// strings when libpng longjmps out of a damaged PNG, GDCM 3.0's JPEG-LS codec on a
// damaged frame (JPEGLSCodec::Decode returns without freeing its buffer). And one
// that is not an error path: HDF5 1.10's H5LTopen_file_image with
// H5LT_FILE_IMAGE_DONT_COPY | DONT_RELEASE (how the importer reads an HDF5 file from
// memory, in place) never frees its 72-byte callback state — a six-line C program that
// opens and closes a file image shows it; without DONT_RELEASE it is freed, but then
// HDF5 would free our buffer. Leaks in our own code stay reported: a suppression
// matches only stacks that pass through these libraries or functions.
extern "C" __attribute__((used, visibility("default"))) const char* __lsan_default_suppressions() {
  return "leak:libnetcdf.so\n"
         "leak:H5LTopen_file_image\n"
         "leak:gdcm::JPEGLSCodec::Decode\n"
         "leak:libhdf5_serial.so\n"
         "leak:libhdf5.so\n"
         "leak:libOpenImageIO.so\n"
         "leak:libpng16.so\n";
}
