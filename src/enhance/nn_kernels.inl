// The convolution inner loops, written once and compiled per instruction set: the including
// file defines DARKSLAM_NN_NS (namespace), DARKSLAM_NN_VW (floats per vector register) and
// DARKSLAM_NN_MAX_BLOCK (most output channels per block: as many accumulators as the registers
// hold) and is built with matching -m flags.
//
// GCC/Clang vector types (`vec`) are used instead of intrinsics: plain arithmetic on them
// compiles to SSE, AVX2 or AVX-512 as the flags allow, and they make the register blocking
// explicit (BLOCK accumulators of one vector each, which auto-vectorized loops over a local
// array do not reliably keep in registers). Per output row and per tile of VW pixels, every
// input tap is loaded once and multiplied into BLOCK output channels.
#include <cstring>

#include "enhance/nn_kernels.h"

namespace darkslam::enhance::nn::DARKSLAM_NN_NS {

namespace {

constexpr int VW = DARKSLAM_NN_VW;
constexpr int MAX_BLOCK = DARKSLAM_NN_MAX_BLOCK;
typedef float vec __attribute__((vector_size(VW * sizeof(float))));
typedef int ivec __attribute__((vector_size(VW * sizeof(float))));

inline vec load(const float* p) {
  vec v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, vec v, int n) {
  if (n == VW) {
    std::memcpy(p, &v, sizeof v);
  } else {
    std::memcpy(p, &v, static_cast<size_t>(n) * sizeof(float));
  }
}

// exp(x) to ~2 ulp: Cephes expf (range reduction by ln 2 in two parts, degree-6 polynomial).
inline vec exp_approx(vec x) {
  x = x > 88.3762626647949f ? 88.3762626647949f : x;
  x = x < -88.3762626647949f ? -88.3762626647949f : x;
  vec fx = x * 1.44269504088896341f + 0.5f;
  vec t = __builtin_convertvector(__builtin_convertvector(fx, ivec), vec);
  t = t - __builtin_convertvector((t > fx) & 1, vec);  // floor
  x = x - t * 0.693359375f + t * 2.12194440e-4f;
  const vec z = x * x;
  vec y = 1.9875691500e-4f * x + 1.3981999507e-3f;
  y = y * x + 8.3334519073e-3f;
  y = y * x + 4.1665795894e-2f;
  y = y * x + 1.6666665459e-1f;
  y = y * x + 5.0000001201e-1f;
  y = y * z + x + 1.0f;
  const ivec bits = (__builtin_convertvector(t, ivec) + 127) << 23;
  vec scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return y * scale;
}

inline vec activate(vec v, Activation act) {
  switch (act) {
    case Activation::None:
      return v;
    case Activation::Relu:
      return v > 0.0f ? v : 0.0f;
    case Activation::Tanh: {
      v = v > 9.0f ? 9.0f : v;
      v = v < -9.0f ? -9.0f : v;
      const vec e = exp_approx(2.0f * v);
      return (e - 1.0f) / (e + 1.0f);
    }
    case Activation::Sigmoid:
      return 1.0f / (1.0f + exp_approx(-v));
  }
  return v;
}

template <int K, int BLOCK>
void conv_rows(const ConvJob& job, int y0, int y1) {
  constexpr int R = K / 2;
  const int blocks = (job.cout + BLOCK - 1) / BLOCK;
  for (int y = y0; y < y1; ++y) {
    const std::ptrdiff_t row = (y - R) * job.stride - R;
    for (int b = 0; b < blocks; ++b) {
      const float* wb = job.packed + static_cast<std::ptrdiff_t>(b) * job.cin * K * K * BLOCK;
      const int outs = job.cout - b * BLOCK < BLOCK ? job.cout - b * BLOCK : BLOCK;
      for (int x0 = 0; x0 < job.width; x0 += VW) {
        vec acc[BLOCK];
        for (int o = 0; o < BLOCK; ++o) acc[o] = vec{} + job.bias[b * BLOCK + o];
        for (int c = 0; c < job.cin; ++c) {
          const float* src = job.in[c] + row + x0;
          const float* wc = wb + c * K * K * BLOCK;
          for (int ky = 0; ky < K; ++ky) {
            for (int kx = 0; kx < K; ++kx) {
              const vec v = load(src + ky * job.stride + kx);
              const float* w = wc + (ky * K + kx) * BLOCK;
#pragma GCC unroll 16
              for (int o = 0; o < BLOCK; ++o) acc[o] += w[o] * v;
            }
          }
        }
        const int n = job.width - x0 < VW ? job.width - x0 : VW;
        const std::ptrdiff_t at = y * job.stride + x0;
        for (int o = 0; o < outs; ++o) {
          vec v = activate(acc[o], job.act);
          if (job.residual) v += load(job.residual[b * BLOCK + o] + at);
          store(job.out[b * BLOCK + o] + at, v, n);
        }
      }
    }
  }
}

void depthwise_rows(const DepthwiseJob& job, int y0, int y1) {
  for (int y = y0; y < y1; ++y) {
    for (int c = 0; c < job.channels; ++c) {
      const float* w = job.weight + c * 9;
      const float* src = job.in[c] + (y - 1) * job.stride - 1;
      for (int x0 = 0; x0 < job.width; x0 += VW) {
        vec acc = vec{} + job.bias[c];
        for (int ky = 0; ky < 3; ++ky) {
          for (int kx = 0; kx < 3; ++kx) acc += w[ky * 3 + kx] * load(src + ky * job.stride + kx + x0);
        }
        const int n = job.width - x0 < VW ? job.width - x0 : VW;
        store(job.out[c] + y * job.stride + x0, activate(acc, job.act), n);
      }
    }
  }
}

// A vector of n <= VW floats from p (the rest zero) for the row tails.
inline vec load_n(const float* p, int n) {
  if (n == VW) return load(p);
  vec v{};
  std::memcpy(&v, p, static_cast<size_t>(n) * sizeof(float));
  return v;
}

void curve_shared(const float* x, const float* r0, const float* r1, float f, int steps, int n, float* out) {
  for (int i = 0; i < n; i += VW) {
    const int m = n - i < VW ? n - i : VW;
    const vec r = load_n(r0 + i, m) * (1.0f - f) + load_n(r1 + i, m) * f;
    vec v = load_n(x + i, m);
    for (int k = 0; k < steps; ++k) v = v + r * (v * v - v);
    store(out + i, v, m);
  }
}

void curve_steps(const float* x, const float* const* r, int steps, int n, float* out) {
  for (int i = 0; i < n; i += VW) {
    const int m = n - i < VW ? n - i : VW;
    vec v = load_n(x + i, m);
    for (int k = 0; k < steps; ++k) v = v + load_n(r[k] + i, m) * (v * v - v);
    store(out + i, v, m);
  }
}

void retinex(const float* x, const float* s, int n, float* out) {
  for (int i = 0; i < n; i += VW) {
    const int m = n - i < VW ? n - i : VW;
    const vec xv = load_n(x + i, m);
    vec illu = load_n(s + i, m) + xv;
    illu = illu < 1e-4f ? 1e-4f : illu;
    illu = illu > 1.0f ? 1.0f : illu;
    vec r = xv / illu;
    r = r < 0.0f ? 0.0f : r;
    r = r > 1.0f ? 1.0f : r;
    store(out + i, r, m);
  }
}

void to_u8(const float* v, float offset, int n, unsigned char* out) {
  typedef unsigned char bvec __attribute__((vector_size(VW)));
  for (int i = 0; i < n; i += VW) {
    const int m = n - i < VW ? n - i : VW;
    vec s = load_n(v + i, m) * 255.0f + offset;
    s = s < 0.0f ? 0.0f : s;
    s = s > 255.0f ? 255.0f : s;
    const bvec b = __builtin_convertvector(__builtin_convertvector(s, ivec), bvec);
    std::memcpy(out + i, &b, static_cast<size_t>(m));
  }
}

}  // namespace

const KernelSet kernel_set{DARKSLAM_NN_ISA,
                           MAX_BLOCK,
                           {conv_rows<3, 4>, conv_rows<3, 8>, MAX_BLOCK >= 16 ? conv_rows<3, 16> : nullptr},
                           {conv_rows<1, 4>, conv_rows<1, 8>, MAX_BLOCK >= 16 ? conv_rows<1, 16> : nullptr},
                           depthwise_rows,
                           {curve_shared, curve_steps, retinex, to_u8}};

}  // namespace darkslam::enhance::nn::DARKSLAM_NN_NS
