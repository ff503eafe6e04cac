// Every file in tests/config/bad/ is rejected (or warned about) naming the expected JSON path;
// the JSON Schema agrees with the loader on what is structurally wrong.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>

#include "config/building_loader.h"
#include "tests/config/test_support.h"

namespace camnav {
namespace {

using nlohmann::json;

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

struct BadCase {
  std::string file, kind, path, contains;
  bool schema_valid = false;
};

void PrintTo(const BadCase& c, std::ostream* out) { *out << c.file; }

std::vector<BadCase> Cases() {
  std::vector<BadCase> cases;
  for (const auto& c : ReadJson(testing::SourcePath("tests/config/bad/manifest.json"))) {
    cases.push_back({c["file"], c["kind"], c["path"], c["contains"], c["schema_valid"]});
  }
  return cases;
}

std::string Describe(const std::vector<config::Problem>& problems) {
  std::string out;
  for (const auto& p : problems) out += "\n  " + p.ToString();
  return out;
}

class BadBuilding : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadBuilding, NamesThePathAndProblem) {
  const BadCase& c = GetParam();
  const auto result = config::LoadBuildingFile(testing::SourcePath("tests/config/bad/" + c.file),
                                               testing::FixedEnvOptions());
  const auto& problems = c.kind == "error" ? result.errors : result.warnings;
  if (c.kind == "error") {
    EXPECT_FALSE(result.ok()) << c.file;
  } else {
    EXPECT_TRUE(result.ok()) << c.file << Describe(result.errors);
  }
  const bool found = std::any_of(problems.begin(), problems.end(), [&](const config::Problem& p) {
    return p.path == c.path && p.message.find(c.contains) != std::string::npos;
  });
  EXPECT_TRUE(found) << c.file << ": expected " << c.kind << " at '" << c.path << "' containing '"
                     << c.contains << "', got errors:" << Describe(result.errors)
                     << "\nwarnings:" << Describe(result.warnings);
}

std::string CaseName(const ::testing::TestParamInfo<BadCase>& param_info) {
  std::string name = param_info.param.file.substr(0, param_info.param.file.size() - 5);
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

INSTANTIATE_TEST_SUITE_P(Files, BadBuilding, ::testing::ValuesIn(Cases()), CaseName);

TEST(BadBuildings, AtLeastTwentyFiveCases) { EXPECT_GE(Cases().size(), 25u); }

class SchemaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const json schema_doc = ReadJson(testing::SourcePath("config/schema/building.schema.json"));
    valijson::SchemaParser parser;
    valijson::adapters::NlohmannJsonAdapter adapter(schema_doc);
    parser.populateSchema(adapter, schema_);
  }
  bool Valid(const json& doc) {
    valijson::Validator validator;
    valijson::adapters::NlohmannJsonAdapter adapter(doc);
    return validator.validate(schema_, adapter, nullptr);
  }
  valijson::Schema schema_;
};

TEST_F(SchemaTest, AcceptsTheGoodFiles) {
  EXPECT_TRUE(Valid(ReadJson(testing::SourcePath("floorplans/demo/building.json"))));
  EXPECT_TRUE(Valid(ReadJson(testing::SourcePath("tests/config/good/base.json"))));
}

TEST_F(SchemaTest, AgreesWithTheLoaderOnStructuralMistakes) {
  for (const BadCase& c : Cases()) {
    json doc;
    try {
      doc = ReadJson(testing::SourcePath("tests/config/bad/" + c.file));
    } catch (const json::exception&) {
      continue;  // not JSON at all: nothing for a schema to say
    }
    if (doc.is_object() && doc.contains("format") && doc["format"].is_array()) continue;
    EXPECT_EQ(Valid(doc), c.schema_valid)
        << c.file
        << (c.schema_valid ? " should pass the schema (only the loader can tell)"
                           : " should fail the schema");
  }
}

}  // namespace
}  // namespace camnav
