// make_enhancer() and list_methods(): the table of methods, their parameters and defaults.
#include "enhance/enhancer.h"

#include <fmt/format.h>

#include <functional>

#include "common/error.h"
#include "enhance/learned.h"
#include "enhance/methods.h"
#include "enhance/spec.h"
#include "enhance/weights.h"

namespace darkslam::enhance {

namespace {

using Factory = std::function<std::unique_ptr<Enhancer>(ParamReader& params, const EnhancerOptions& options)>;

struct MethodDef {
  MethodInfo info;
  std::vector<std::string> positional;  // keys of values given without a key
  Factory make;
};

std::unique_ptr<Enhancer> make_onnx_from(ParamReader& p) {
  OnnxOptions o;
  o.path = p.required_text("path");
  o.preset = p.choice("preset", "none", {"none", "enlightengan"});
  if (o.preset == "enlightengan") {
    o.in_lo = 0.0, o.in_hi = 1.0, o.out_lo = -1.0, o.out_hi = 1.0;
    o.rgb = true, o.pad = "plus", o.pad_to = 16, o.rounding = Rounding::Truncate;
  }
  if (p.has("in")) parse_range(p.text("in", ""), "onnx parameter in", o.in_lo, o.in_hi);
  if (p.has("out")) parse_range(p.text("out", ""), "onnx parameter out", o.out_lo, o.out_hi);
  o.rgb = p.choice("order", o.rgb ? "rgb" : "bgr", {"rgb", "bgr"}) == "rgb";
  o.pad = p.choice("pad", o.pad, {"none", "up", "plus"});
  o.pad_to = p.integer("pad_to", o.pad_to, 1, 1024);
  o.rounding = p.choice("round", o.rounding == Rounding::Nearest ? "nearest" : "trunc", {"trunc", "nearest"}) == "nearest"
                   ? Rounding::Nearest
                   : Rounding::Truncate;
  p.finish();
  return make_onnx(o);
}

std::unique_ptr<Enhancer> make_auto_from(ParamReader& p) {
  AutoOptions o;
  o.lit = p.number("lit", o.lit, 0.0, 0.99);
  o.target = p.number("target", o.target, 0.01, 0.99);
  o.white = p.number("white", o.white, 0.05, 1.0);
  o.max_gain = p.number("max_gain", o.max_gain, 1.0, 1000.0);
  o.max_gamma = p.number("max_gamma", o.max_gamma, 1.0, 5.0);
  o.tau_s = p.number("tau", o.tau_s, 0.0, 60.0);
  o.snap = p.number("snap", o.snap, 1.01, 1000.0);
  o.denoise = p.choice("denoise", o.denoise, {"bilateral", "none"});
  o.strength = p.number("strength", o.strength, 0.1, 20.0);
  o.min_noise = p.number("min_noise", o.min_noise, 0.0, 255.0);
  o.fps = p.number("fps", o.fps, 0.1, 1000.0);
  p.finish();
  if (o.lit > o.target) {
    fail("enhancer spec 'auto': parameter lit ({}) must be at most target ({}): a frame the curve would brighten "
         "cannot count as well lit",
         format_number(o.lit), format_number(o.target));
  }
  if (o.target >= o.white) {
    fail("enhancer spec 'auto': parameter target ({}) must be below white ({}): the mean cannot be brighter than "
         "the white point",
         format_number(o.target), format_number(o.white));
  }
  return make_auto(o);
}

const std::vector<MethodDef>& methods() {
  static const std::vector<MethodDef> table{
      {{"auto",
        "lit=0.2 (mean brightness, fraction of 255, from which a frame is left alone; the correction fades in "
        "below and is full from lit / 2 down), target=0.4 (mean output brightness, fraction of 255), white=0.9 (where the 99.5th percentile goes), "
        "max_gain=64, max_gamma=2.5, tau=0.25 (seconds: how fast the parameters follow the light; 0: per frame), "
        "snap=2 (a gain change larger than this factor is taken at once), denoise=bilateral (or none), "
        "strength=2.5 (bilateral range in units of the output noise), min_noise=2 (levels; less is not "
        "denoised), fps=30 (frame rate assumed without timestamps)",
        "per frame from its measured exposure and noise: nothing when well lit, else a gain to the scene's white, "
        "a gamma curve to the target brightness and noise-matched denoising; temporally smoothed (the default)"},
       {},
       [](ParamReader& p, const EnhancerOptions&) { return make_auto_from(p); }},
      {{"none", "", "the input as gray, unchanged"},
       {},
       [](ParamReader& p, const EnhancerOptions&) {
         p.finish();
         return make_none();
       }},
      {{"gamma", "g=2 (out = 255 (in / 255)^(1 / g); positional: gamma:4)", "gamma curve (lookup table)"},
       {"g"},
       [](ParamReader& p, const EnhancerOptions&) {
         const double g = p.number("g", 2.0, 0.01, 100.0);
         p.finish();
         return make_gamma(g);
       }},
      {{"hist", "", "global histogram equalization (cv::equalizeHist)"},
       {},
       [](ParamReader& p, const EnhancerOptions&) {
         p.finish();
         return make_hist();
       }},
      {{"clahe", "clip=2 (contrast limit), tiles=8 (grid of tiles x tiles)",
        "contrast-limited adaptive histogram equalization (cv::CLAHE)"},
       {},
       [](ParamReader& p, const EnhancerOptions&) {
         const double clip = p.number("clip", 2.0, 0.01, 1000.0);
         const int tiles = p.integer("tiles", 8, 1, 64);
         p.finish();
         return make_clahe(clip, tiles);
       }},
      {{"zerodce", "", "Zero-DCE (CVPR 2020), weights zerodce.json/.f32.bin; CC BY-NC 4.0, non-commercial research only"},
       {},
       [](ParamReader& p, const EnhancerOptions& o) {
         p.finish();
         return make_learned(make_zerodce(load_model_weights(resolve_models_dir(o.models_dir), "zerodce")));
       }},
      {{"zerodcepp", "scale=12 (the network runs at 1/scale of the input; positional: zerodcepp:8)",
        "Zero-DCE++ (TPAMI 2021), weights zerodcepp.json/.f32.bin; CC BY-NC 4.0, non-commercial research only"},
       {"scale"},
       [](ParamReader& p, const EnhancerOptions& o) {
         const int scale = p.integer("scale", 12, 1, 64);
         p.finish();
         return make_learned(make_zerodcepp(load_model_weights(resolve_models_dir(o.models_dir), "zerodcepp"), scale));
       }},
      {{"learned", "model (required; positional: learned:MODEL): a weight manifest MODEL.json written by darkslam "
        "train-enhancer, or the name of a shipped one (learned:darkslam_gan, data/models/), scale=0 (the network "
        "runs at 1/scale; 0: the image's longer side / 53, e.g. 12 at 640x480, as trained)",
        "DarkSLAM's own enhancer (darkslam train-enhancer: Zero-DCE++'s topology, EnlightenGAN + zero-reference + "
        "task losses); the shipped darkslam_gan is CC BY 4.0, see README"},
       {"model"},
       [](ParamReader& p, const EnhancerOptions&) {
         const std::string model = p.required_text("model");
         const int scale = p.integer("scale", 0, 0, 64);
         p.finish();
         return make_learned(make_trained_curve_model(model, scale));
       }},
      {{"sci", "level=medium (easy, medium or difficult; positional: sci:easy)",
        "SCI (CVPR 2022), weights sci_LEVEL.json/.f32.bin; MIT"},
       {"level"},
       [](ParamReader& p, const EnhancerOptions& o) {
         const std::string level = p.choice("level", "medium", {"easy", "medium", "difficult"});
         p.finish();
         return make_learned(make_sci(load_model_weights(resolve_models_dir(o.models_dir), "sci_" + level), level));
       }},
      {{"onnx",
        "path (required; positional: onnx:PATH), preset=none (enlightengan: in=0..1, out=-1..1, order=rgb, pad=plus, "
        "pad_to=16, round=trunc), in=0..1 and out=0..1 (value ranges), order=rgb (or bgr), pad=none (up: to a "
        "multiple of pad_to; plus: (size / pad_to + 1) * pad_to), pad_to=16, round=trunc (or nearest)",
        "any image-to-image ONNX model (1x3xHxW in, 1x3 or 1x1 out) through OpenCV DNN; paths may not contain ','"},
       {"path"},
       [](ParamReader& p, const EnhancerOptions&) { return make_onnx_from(p); }},
  };
  return table;
}

}  // namespace

std::unique_ptr<Enhancer> make_enhancer(const std::string& spec, const EnhancerOptions& options) {
  const ParsedSpec parsed = parse_spec(spec);
  // Check every part before anything heavy (weights, models) is loaded.
  std::vector<std::unique_ptr<Denoiser>> denoisers;
  for (const SpecPart& part : parsed.denoisers) {
    ParamReader reader(part, spec);
    denoisers.push_back(make_denoiser(reader, part.name));
  }
  for (const MethodDef& m : methods()) {
    if (m.info.name != parsed.method.name) continue;
    ParamReader reader(parsed.method, spec, m.positional);
    auto enhancer = m.make(reader, options);
    if (denoisers.empty()) return enhancer;
    return make_denoised(std::move(enhancer), std::move(denoisers));
  }
  std::vector<std::string> names;
  for (const MethodDef& m : methods()) names.push_back(m.info.name);
  fail("enhancer spec '{}': unknown method '{}' (expected one of {}; see darkslam enhance --list)", spec,
       parsed.method.name, fmt::join(names, ", "));
}

std::vector<MethodInfo> list_methods() {
  std::vector<MethodInfo> out;
  for (const MethodDef& m : methods()) out.push_back(m.info);
  for (MethodInfo& d : denoiser_infos()) out.push_back(std::move(d));
  return out;
}

}  // namespace darkslam::enhance
