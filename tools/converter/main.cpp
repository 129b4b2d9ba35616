// brick-convert: any supported volume → a verified multiresolution .brick file.
#include <malloc.h>

#include <variant>

#include "convert_command.hpp"

int main(int argc, char** argv) {
  // Fixed mmap threshold: large buffers go straight back to the OS when freed,
  // so resident memory follows the budget instead of the allocator's history.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  auto parsed = brickconv::parse_convert_command(argc, argv);
  if (const int* stop = std::get_if<int>(&parsed)) return *stop;
  return brickconv::run_convert(std::get<brickconv::ConvertCommand>(parsed));
}
