// libFuzzer target: the building loader must never crash, hang or leak on arbitrary bytes, and
// must either yield a Building or at least one error.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <nlohmann/json.hpp>

#include "config/building_json.h"
#include "config/building_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  camnav::config::LoadOptions options;
  options.base_dir = "/nonexistent-fuzz-dir";
  options.getenv = [](const std::string& name) -> std::optional<std::string> {
    if (name == "CAM_USER" || name == "CAM_PASS") return "x";
    return std::nullopt;
  };
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto result = camnav::config::LoadBuildingText(text, options);
  if (result.ok() == !result.errors.empty()) std::abort();
  if (result.ok()) {
    // Everything downstream reads these; they must be consistent.
    const auto& b = *result.building;
    for (const auto& l : b.links()) {
      if (l.from >= b.landmarks().size() || l.to >= b.landmarks().size()) std::abort();
    }
    (void)camnav::config::PublicBuildingJson(b).dump();
    (void)camnav::config::Summarize(b);
  }
  return 0;
}
