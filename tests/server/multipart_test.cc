#include "server/multipart.h"

#include <gtest/gtest.h>

namespace camnav::server {
namespace {

constexpr std::string_view kType = "multipart/form-data; boundary=\"XyZ\"";

TEST(Multipart, ReadsNamedPartsWithTheirBytes) {
  const std::string body =
      "--XyZ\r\nContent-Disposition: form-data; name=\"image\"; filename=\"a.jpg\"\r\n"
      "Content-Type: image/jpeg\r\n\r\n\xff\xd8\r\n--\x01\r\n--XyZ\r\n"
      "content-disposition: form-data; name=intrinsics\r\n\r\n{\"fx\": 1}\r\n--XyZ--\r\n";
  const auto parsed = ParseMultipart(kType, body);
  ASSERT_TRUE(std::holds_alternative<std::vector<FormPart>>(parsed))
      << std::get<std::string>(parsed);
  const auto& parts = std::get<std::vector<FormPart>>(parsed);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].name, "image");
  EXPECT_EQ(parts[0].filename, "a.jpg");
  EXPECT_EQ(parts[0].content_type, "image/jpeg");
  EXPECT_EQ(parts[0].body, "\xff\xd8\r\n--\x01");  // a CRLF and dashes inside are data
  EXPECT_EQ(parts[1].name, "intrinsics");
  EXPECT_EQ(parts[1].body, "{\"fx\": 1}");
}

TEST(Multipart, NamesWhatIsWrong) {
  const auto problem = [](std::string_view type, std::string_view body) {
    const auto parsed = ParseMultipart(type, body);
    const auto* why = std::get_if<std::string>(&parsed);
    return why ? *why : std::string("(parsed)");
  };
  EXPECT_EQ(problem("application/json", "{}"), "not multipart/form-data");
  EXPECT_NE(problem("multipart/form-data", "").find("boundary"), std::string::npos);
  EXPECT_NE(problem(kType, "hello").find("does not start"), std::string::npos);
  EXPECT_NE(problem(kType, "--XyZ\r\nContent-Disposition: form-data; name=\"a\"\r\n\r\nno end")
                .find("\"a\" does not end"),
            std::string::npos);
  EXPECT_NE(
      problem(kType, "--XyZ\r\nContent-Disposition: form-data\r\n\r\nx\r\n--XyZ--").find("no name"),
      std::string::npos);
  EXPECT_NE(problem(kType, "--XyZ\r\nContent-Disposition: form-data; name=\"a\"").find("headers"),
            std::string::npos);
  std::string many;
  for (int i = 0; i < 17; ++i)
    many += "--XyZ\r\nContent-Disposition: form-data; name=\"p\"\r\n\r\nv\r\n";
  many += "--XyZ--";
  EXPECT_NE(problem(kType, many).find("more than 16 parts"), std::string::npos);
}

}  // namespace
}  // namespace camnav::server
