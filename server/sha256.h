// SHA-256 (FIPS 180-4), for storing the admin token hashed and for content digests.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace camnav::server {

std::array<uint8_t, 32> Sha256(std::string_view data);
std::string Sha256Hex(std::string_view data);

// Equal contents, in time that depends only on the length (for secrets).
bool ConstantTimeEqual(const std::array<uint8_t, 32>& a, const std::array<uint8_t, 32>& b);

}  // namespace camnav::server
