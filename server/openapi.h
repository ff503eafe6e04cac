// The OpenAPI 3 document of camnavd's HTTP API (server/api/openapi.json, compiled in), served at
// /openapi.json; the tests check the daemon's real answers against it.
#pragma once

#include <string_view>

namespace camnav::server {

std::string_view OpenApiDocument();

}  // namespace camnav::server
