// morphpack: base64 (RFC 4648, standard alphabet, '=' padding), for data: URIs.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace morphpack {

/// The base64 text of `data` (4 characters per 3 bytes, padded with '='; "" for no bytes).
std::string encodeBase64(const std::vector<uint8_t>& data);

}  // namespace morphpack
