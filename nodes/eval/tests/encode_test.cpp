#include "ibrflow/eval/encode.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow::eval;

TEST(Encode, Base64KnownVectors) {
  // RFC 4648 section 10.
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foob"), "Zm9vYg==");
  EXPECT_EQ(base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64(std::string("\xff\x00\xfe", 3)), "/wD+");
}

TEST(Encode, PngDataUriDecodesBackToTheImage) {
  cv::Mat img(5, 7, CV_8UC3);
  cv::randu(img, 0, 255);
  const std::string uri = png_data_uri(img);
  const std::string prefix = "data:image/png;base64,";
  ASSERT_EQ(uri.rfind(prefix, 0), 0u);
  // Decode by hand: the inverse of base64 over the alphabet.
  const std::string b = uri.substr(prefix.size());
  const std::string alpha = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<uchar> bytes;
  unsigned acc = 0;
  int bits = 0;
  for (char c : b) {
    if (c == '=') break;
    acc = acc << 6 | static_cast<unsigned>(alpha.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes.push_back(static_cast<uchar>(acc >> bits & 0xff));
    }
  }
  const cv::Mat back = cv::imdecode(bytes, cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);
  EXPECT_THROW(png_data_uri(cv::Mat()), std::runtime_error);
}

TEST(Encode, HtmlEscapeAndNumbers) {
  EXPECT_EQ(html_escape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  EXPECT_EQ(html_escape("plain"), "plain");
  EXPECT_EQ(format_number(20 * std::log10(255.0 / 10.0), 4), "28.13");
  EXPECT_EQ(format_number(0.5), "0.5");
  EXPECT_EQ(format_number(NAN), "nan");
}
