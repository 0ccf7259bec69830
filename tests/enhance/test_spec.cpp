#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"
#include "enhance/enhancer.h"
#include "enhance/spec.h"

using namespace darkslam;
using namespace darkslam::enhance;
using ::testing::HasSubstr;

namespace {

// The message of the Error `spec` raises (fails the test if it raises none).
std::string error_of(const std::string& spec) {
  try {
    make_enhancer(spec);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for spec '" << spec << "'";
  return "";
}

}  // namespace

TEST(EnhanceSpec, ParsesMethodParametersAndDenoisers) {
  const ParsedSpec p = parse_spec("clahe:clip=3,tiles=4+denoise=bilateral,d=7+denoise=temporal");
  EXPECT_EQ(p.method.name, "clahe");
  ASSERT_EQ(p.method.named.size(), 2u);
  EXPECT_EQ(p.method.named[0], (std::pair<std::string, std::string>{"clip", "3"}));
  EXPECT_EQ(p.method.named[1], (std::pair<std::string, std::string>{"tiles", "4"}));
  ASSERT_EQ(p.denoisers.size(), 2u);
  EXPECT_EQ(p.denoisers[0].name, "bilateral");
  EXPECT_EQ(p.denoisers[0].named[0], (std::pair<std::string, std::string>{"d", "7"}));
  EXPECT_EQ(p.denoisers[1].name, "temporal");
  EXPECT_TRUE(p.denoisers[1].named.empty());

  const ParsedSpec g = parse_spec("gamma:4");
  EXPECT_EQ(g.method.name, "gamma");
  EXPECT_EQ(g.method.positional, std::vector<std::string>{"4"});
  // A '+' that does not start "+denoise=" belongs to the value (paths).
  const ParsedSpec o = parse_spec("onnx:/models/a+b.onnx,preset=enlightengan");
  EXPECT_EQ(o.method.positional, std::vector<std::string>{"/models/a+b.onnx"});
}

TEST(EnhanceSpec, CanonicalSpecsRoundTrip) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"none", "none"},
      {"gamma:2", "gamma:g=2"},
      {"gamma:g=0.5", "gamma:g=0.5"},
      {"hist", "hist"},
      {"clahe", "clahe:clip=2,tiles=8"},
      {"clahe:tiles=4,clip=3.5", "clahe:clip=3.5,tiles=4"},
      {"gamma:4+denoise=bilateral", "gamma:g=4+denoise=bilateral,d=5,sigma_color=20,sigma_space=3,at=post"},
      {"none+denoise=temporal,alpha=0.25,at=pre", "none+denoise=temporal,alpha=0.25,threshold=20,at=pre"},
      {"hist+denoise=guided+denoise=nlm,h=5",
       "hist+denoise=guided,radius=4,eps=100,at=post+denoise=nlm,h=5,template=7,search=21,at=post"},
  };
  for (const auto& [spec, canonical] : cases) {
    SCOPED_TRACE(spec);
    const auto e = make_enhancer(spec);
    EXPECT_EQ(e->spec(), canonical);
    EXPECT_EQ(make_enhancer(e->spec())->spec(), canonical);
  }
}

TEST(EnhanceSpec, UnknownMethodNamesTheChoices) {
  const std::string m = error_of("brighten:2");
  EXPECT_THAT(m, HasSubstr("unknown method 'brighten'"));
  EXPECT_THAT(m, HasSubstr("gamma"));
  EXPECT_THAT(m, HasSubstr("sci"));
  EXPECT_THAT(error_of(""), HasSubstr("empty enhancer spec"));
  EXPECT_THAT(error_of(":2"), HasSubstr("no method name"));
}

TEST(EnhanceSpec, UnknownParametersAreRejected) {
  EXPECT_THAT(error_of("clahe:clipp=2"), HasSubstr("unknown parameter clipp of clahe (expected clip, tiles)"));
  EXPECT_THAT(error_of("hist:x=1"), HasSubstr("hist takes no parameters"));
  EXPECT_THAT(error_of("hist:1"), HasSubstr("takes no value without a key"));
  EXPECT_THAT(error_of("gamma:2,3"), HasSubstr("at most 1 value"));
  EXPECT_THAT(error_of("gamma:2,g=3"), HasSubstr("parameter g of gamma given twice"));
  EXPECT_THAT(error_of("none+denoise=bilateral,radius=3"), HasSubstr("unknown parameter radius of bilateral"));
}

TEST(EnhanceSpec, MalformedValuesSayWhatWasExpected) {
  EXPECT_THAT(error_of("gamma:"), HasSubstr("nothing after ':'"));
  EXPECT_THAT(error_of("gamma:g="), HasSubstr("malformed parameter 'g='"));
  EXPECT_THAT(error_of("gamma:=2"), HasSubstr("malformed parameter '=2'"));
  EXPECT_THAT(error_of("clahe:clip=2,,tiles=3"), HasSubstr("empty parameter"));
  EXPECT_THAT(error_of("gamma:abc"), HasSubstr("parameter g of gamma: expected a number in [0.01, 100], got 'abc'"));
  EXPECT_THAT(error_of("gamma:2x"), HasSubstr("got '2x'"));
  EXPECT_THAT(error_of("gamma:-1"), HasSubstr("got '-1'"));
  EXPECT_THAT(error_of("clahe:tiles=0"), HasSubstr("parameter tiles of clahe: expected an integer in [1, 64], got '0'"));
  EXPECT_THAT(error_of("clahe:tiles=2.5"), HasSubstr("got '2.5'"));
  EXPECT_THAT(error_of("sci:extreme"), HasSubstr("expected one of easy, medium, difficult, got 'extreme'"));
  EXPECT_THAT(error_of("zerodcepp:scale=0"), HasSubstr("parameter scale of zerodcepp"));
  EXPECT_THAT(error_of("onnx:preset=enlightengan"), HasSubstr("onnx needs parameter path"));
  EXPECT_THAT(error_of("onnx:m.onnx,in=1..0"), HasSubstr("expected a value range LO..HI"));
  EXPECT_THAT(error_of("onnx:/nonexistent/m.onnx"), HasSubstr("onnx model /nonexistent/m.onnx not found"));
}

TEST(EnhanceSpec, MalformedDenoisersAreRejected) {
  EXPECT_THAT(error_of("none+denoise="), HasSubstr("without a denoiser name"));
  EXPECT_THAT(error_of("none+denoise=median"), HasSubstr("unknown denoiser 'median'"));
  EXPECT_THAT(error_of("none+denoise=bilateral,d=x"), HasSubstr("parameter d of bilateral"));
  EXPECT_THAT(error_of("none+denoise=nlm,template=4"), HasSubstr("must be odd"));
  EXPECT_THAT(error_of("none+denoise=guided,at=middle"), HasSubstr("expected one of post, pre"));
  // Spec errors come before any weights are looked for.
  EXPECT_THAT(error_of("sci:medium+denoise=median"), HasSubstr("unknown denoiser"));
}

TEST(EnhanceSpec, EveryListedMethodIsDocumented) {
  const auto methods = list_methods();
  std::vector<std::string> names;
  for (const auto& m : methods) {
    names.push_back(m.name);
    EXPECT_FALSE(m.summary.empty()) << m.name;
  }
  for (const char* n : {"none", "gamma", "hist", "clahe", "zerodce", "zerodcepp", "sci", "onnx", "+denoise=bilateral",
                        "+denoise=guided", "+denoise=nlm", "+denoise=temporal"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
  for (const auto& m : methods) {
    if (m.name == "clahe") {
      EXPECT_THAT(m.parameters, HasSubstr("clip=2"));
    }
    if (m.name == "zerodcepp") {
      EXPECT_THAT(m.parameters, HasSubstr("scale=12"));
    }
  }
}
