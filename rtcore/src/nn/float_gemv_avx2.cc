// The float GEMV of fully_connected_f32 at the int8 kernels' ISA level: AVX2 + FMA, picked at
// run time, so that `xdtool bench`'s float / int8 ratio compares like with like (the release
// build targets generic x86-64, where Eigen's float path is SSE2). Same block shape as the
// int8 kernels: 4 weight rows x 2 input rows (or 8 x 1), accumulators in registers.
// Not bit-identical to the Eigen path (FMA rounds once, and the summation order differs): the
// float path is a comparison path, never hashed.
#include "fully_connected_internal.h"

#if defined(XD_HAVE_AVX2_PATH)
#include <immintrin.h>

namespace xd::nn::detail {
namespace {

#define XD_FMA __attribute__((target("avx2,fma"))) inline

XD_FMA float hsum(__m256 v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 0x55)));
}

XD_FMA float finish(float acc, const float* w, const float* x, int32_t vec_end, int32_t in, const float* bias,
                    int32_t o, bool relu) {
  for (int32_t i = vec_end; i < in; ++i) acc += w[i] * x[i];
  if (bias != nullptr) acc += bias[o];
  return relu && acc < 0.0f ? 0.0f : acc;
}

}  // namespace

bool cpu_has_avx2_fma() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }

__attribute__((target("avx2,fma"))) void fully_connected_f32_avx2_fma(const FcDims& dims, const float* input,
                                                                      const float* weights, const float* bias,
                                                                      bool relu, float* output) {
  const int32_t in = dims.in_features, out = dims.out_features;
  const int32_t vec_end = in - in % 8;
  int32_t b = 0;
  for (; b + 2 <= dims.batches; b += 2) {  // pairs of input rows: each weight load feeds two
    const float* x0 = input + static_cast<size_t>(b) * in;
    const float* x1 = x0 + in;
    float* y0 = output + static_cast<size_t>(b) * out;
    float* y1 = y0 + out;
    for (int32_t o0 = 0; o0 < out; o0 += 4) {
      const int32_t rows = out - o0 < 4 ? out - o0 : 4;
      const float* w[4];
      for (int r = 0; r < 4; ++r) w[r] = weights + static_cast<size_t>(o0 + (r < rows ? r : 0)) * in;
      __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0, c0 = a0, c1 = a0, c2 = a0, c3 = a0;
      for (int32_t i = 0; i < vec_end; i += 8) {
        const __m256 u = _mm256_loadu_ps(x0 + i), v = _mm256_loadu_ps(x1 + i);
        const __m256 w0 = _mm256_loadu_ps(w[0] + i), w1 = _mm256_loadu_ps(w[1] + i);
        const __m256 w2 = _mm256_loadu_ps(w[2] + i), w3 = _mm256_loadu_ps(w[3] + i);
        a0 = _mm256_fmadd_ps(w0, u, a0);
        a1 = _mm256_fmadd_ps(w1, u, a1);
        a2 = _mm256_fmadd_ps(w2, u, a2);
        a3 = _mm256_fmadd_ps(w3, u, a3);
        c0 = _mm256_fmadd_ps(w0, v, c0);
        c1 = _mm256_fmadd_ps(w1, v, c1);
        c2 = _mm256_fmadd_ps(w2, v, c2);
        c3 = _mm256_fmadd_ps(w3, v, c3);
      }
      const float sa[4] = {hsum(a0), hsum(a1), hsum(a2), hsum(a3)};
      const float sc[4] = {hsum(c0), hsum(c1), hsum(c2), hsum(c3)};
      for (int r = 0; r < rows; ++r) {
        y0[o0 + r] = finish(sa[r], w[r], x0, vec_end, in, bias, o0 + r, relu);
        y1[o0 + r] = finish(sc[r], w[r], x1, vec_end, in, bias, o0 + r, relu);
      }
    }
  }
  for (; b < dims.batches; ++b) {  // a single row left
    const float* x0 = input + static_cast<size_t>(b) * in;
    float* y0 = output + static_cast<size_t>(b) * out;
    for (int32_t o0 = 0; o0 < out; o0 += 4) {
      const int32_t rows = out - o0 < 4 ? out - o0 : 4;
      const float* w[4];
      for (int r = 0; r < 4; ++r) w[r] = weights + static_cast<size_t>(o0 + (r < rows ? r : 0)) * in;
      __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
      for (int32_t i = 0; i < vec_end; i += 8) {
        const __m256 u = _mm256_loadu_ps(x0 + i);
        a0 = _mm256_fmadd_ps(_mm256_loadu_ps(w[0] + i), u, a0);
        a1 = _mm256_fmadd_ps(_mm256_loadu_ps(w[1] + i), u, a1);
        a2 = _mm256_fmadd_ps(_mm256_loadu_ps(w[2] + i), u, a2);
        a3 = _mm256_fmadd_ps(_mm256_loadu_ps(w[3] + i), u, a3);
      }
      const float sa[4] = {hsum(a0), hsum(a1), hsum(a2), hsum(a3)};
      for (int r = 0; r < rows; ++r) y0[o0 + r] = finish(sa[r], w[r], x0, vec_end, in, bias, o0 + r, relu);
    }
  }
}

}  // namespace xd::nn::detail

#else

namespace xd::nn::detail {

bool cpu_has_avx2_fma() { return false; }
void fully_connected_f32_avx2_fma(const FcDims&, const float*, const float*, const float*, bool, float*) {}

}  // namespace xd::nn::detail

#endif
