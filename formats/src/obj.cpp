#include "morphpack/formats/obj.h"

namespace morphpack {

Result<Mesh> readObj(const char* data, size_t size) {
  return unsupported("OBJ reader not implemented yet");
}

}  // namespace morphpack
