// The blocked GEMM and the GEMV loops shared by the AVX2 and AVX-512 kernels (gemm_kernels.h),
// written once against a small vector interface.
//
// NOT a normal header: it is textually included by gemm_kernels_avx2.cc and
// gemm_kernels_avx512.cc INSIDE an anonymous namespace, after they define
//   MNEMO_GEMM_TARGET  the function attribute (__attribute__((target("..."))), always inlined), and
//   struct Simd        V (the register type), kWidth (floats per V), Zero, Set1, Load, Store,
//                      LoadFirst(p, n) / StoreFirst(p, v, n) (the first n < kWidth lanes; the
//                      others read as 0, resp. untouched), Fma(a, b, acc) = a·b + acc, Sum(v);
//   kMrVectors, kNr    the micro-kernel tile: MR = kMrVectors·kWidth rows × kNr columns.
// Everything here therefore has internal linkage and is compiled for that TU's instruction set
// only; it includes nothing (the including TU includes <cstddef> / <algorithm> first).
//
// Loop nest (Goto & van de Geijn 2008, BLIS's five loops around the micro-kernel):
//   for jc in steps of nc:              columns of C and op(B)
//     for pc in steps of kc:            the inner dimension
//       pack op(B)[pc:pc+kc, jc:jc+nc] into NR-wide micro-panels (p-major, zero-padded)
//       for ic in steps of mc:          rows of C and op(A)
//         pack op(A)[ic:ic+mc, pc:pc+kc] into MR-tall micro-panels (p-major, zero-padded)
//         for jr, ir over micro-tiles:  C[ir:ir+MR, jr:jr+NR] (+)= Apanel · Bpanel
// The first kc block stores β C + A B (β = 0 never reads C, so NaN garbage is overwritten); the
// later blocks add to C. Every sum is formed in this fixed order with fused multiply–adds, so a
// path gives the same bits for the same inputs, and different paths (Eigen's SSE2 kernel, which
// multiplies and adds separately, AVX2's, AVX-512's) differ in the last bits only.

constexpr std::ptrdiff_t kMr = kMrVectors * Simd::kWidth;

// ---------------------------------------------------------------------------------------------
// Packing. A micro-panel of op(A) holds rows [i0, i0 + MR) for p in [0, kc): pa[p·MR + i]. A
// micro-panel of op(B) holds columns [j0, j0 + NR): pb[p·NR + j]. Rows / columns past the edge
// are zero (never garbage: an uninitialised subnormal or NaN would slow down or poison nothing
// we store, but zeros keep the padded lanes cheap and inert).

// op(A) = A (A m×k column-major): each p of a micro-panel is MR contiguous floats of column p.
MNEMO_GEMM_TARGET void PackANoTrans(
    const float* a, std::ptrdiff_t lda, std::ptrdiff_t rows, std::ptrdiff_t kc, float* pa) {
  for (std::ptrdiff_t i0 = 0; i0 < rows; i0 += kMr) {
    const std::ptrdiff_t mr = std::min(kMr, rows - i0);
    const float* src = a + i0;
    if (mr == kMr) {
      for (std::ptrdiff_t p = 0; p < kc; ++p, src += lda, pa += kMr)
#pragma GCC unroll 4
        for (int v = 0; v < kMrVectors; ++v)
          Simd::Store(pa + v * Simd::kWidth, Simd::Load(src + v * Simd::kWidth));
    } else {
      for (std::ptrdiff_t p = 0; p < kc; ++p, src += lda, pa += kMr)
        for (int v = 0; v < kMrVectors; ++v) {
          const std::ptrdiff_t left = mr - v * Simd::kWidth;
          typename Simd::V x = Simd::Zero();
          if (left >= Simd::kWidth)
            x = Simd::Load(src + v * Simd::kWidth);
          else if (left > 0)
            x = Simd::LoadFirst(src + v * Simd::kWidth, static_cast<int>(left));
          Simd::Store(pa + v * Simd::kWidth, x);
        }
    }
  }
}

// dst[q·ld_dst + i] = src[i·ld_src + q] for i, q < 8: eight 8-float loads, the classic
// unpack / shuffle / permute 8×8 transpose in ymm registers (both instruction sets have AVX2),
// eight 8-float stores.
MNEMO_GEMM_TARGET void Transpose8x8(const float* src,
                                    std::ptrdiff_t ld_src,
                                    float* dst,
                                    std::ptrdiff_t ld_dst) {
  __m256 r[8];
#pragma GCC unroll 8
  for (int i = 0; i < 8; ++i) r[i] = _mm256_loadu_ps(src + i * ld_src);
  __m256 t[8];
#pragma GCC unroll 4
  for (int i = 0; i < 4; ++i) {
    t[2 * i] = _mm256_unpacklo_ps(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = _mm256_unpackhi_ps(r[2 * i], r[2 * i + 1]);
  }
  __m256 u[8];
#pragma GCC unroll 2
  for (int i = 0; i < 2; ++i) {
    u[4 * i + 0] = _mm256_shuffle_ps(t[4 * i], t[4 * i + 2], 0x44);
    u[4 * i + 1] = _mm256_shuffle_ps(t[4 * i], t[4 * i + 2], 0xEE);
    u[4 * i + 2] = _mm256_shuffle_ps(t[4 * i + 1], t[4 * i + 3], 0x44);
    u[4 * i + 3] = _mm256_shuffle_ps(t[4 * i + 1], t[4 * i + 3], 0xEE);
  }
#pragma GCC unroll 4
  for (int q = 0; q < 4; ++q) {
    _mm256_storeu_ps(dst + q * ld_dst, _mm256_permute2f128_ps(u[q], u[q + 4], 0x20));
    _mm256_storeu_ps(dst + (q + 4) * ld_dst, _mm256_permute2f128_ps(u[q], u[q + 4], 0x31));
  }
}

// Transposed copy of a `width`-wide strip: dst[p·width + i] = src[i·ld_src + p] for i < count,
// zero for count <= i < width, p < kc. Used for op(A) = Aᵀ (rows of op(A) are contiguous columns
// of A) and for op(B) = B (columns of op(B) are contiguous): 8×8 register transposes where whole
// blocks fit, scalar copies for the rest.
MNEMO_GEMM_TARGET void PackTransposedStrip(const float* src,
                                           std::ptrdiff_t ld_src,
                                           std::ptrdiff_t count,
                                           std::ptrdiff_t width,
                                           std::ptrdiff_t kc,
                                           float* dst) {
  std::ptrdiff_t p = 0;
  for (; p + 8 <= kc; p += 8) {
    float* d = dst + p * width;
    std::ptrdiff_t i = 0;
    for (; i + 8 <= count; i += 8) Transpose8x8(src + i * ld_src + p, ld_src, d + i, width);
    for (; i < count; ++i) {
      const float* s = src + i * ld_src + p;
#pragma GCC unroll 8
      for (int q = 0; q < 8; ++q) d[q * width + i] = s[q];
    }
    for (; i < width; ++i)
#pragma GCC unroll 8
      for (int q = 0; q < 8; ++q) d[q * width + i] = 0.0f;
  }
  for (; p < kc; ++p) {
    float* d = dst + p * width;
    for (std::ptrdiff_t i = 0; i < count; ++i) d[i] = src[i * ld_src + p];
    for (std::ptrdiff_t i = count; i < width; ++i) d[i] = 0.0f;
  }
}

MNEMO_GEMM_TARGET void PackATrans(
    const float* a, std::ptrdiff_t lda, std::ptrdiff_t rows, std::ptrdiff_t kc, float* pa) {
  // op(A)[i, p] = A[p, i] = a[p + i·lda]
  for (std::ptrdiff_t i0 = 0; i0 < rows; i0 += kMr, pa += kMr * kc)
    PackTransposedStrip(a + i0 * lda, lda, std::min(kMr, rows - i0), kMr, kc, pa);
}

MNEMO_GEMM_TARGET void PackBNoTrans(
    const float* b, std::ptrdiff_t ldb, std::ptrdiff_t cols, std::ptrdiff_t kc, float* pb) {
  // op(B)[p, j] = B[p, j] = b[p + j·ldb]
  for (std::ptrdiff_t j0 = 0; j0 < cols; j0 += kNr, pb += kNr * kc)
    PackTransposedStrip(b + j0 * ldb, ldb, std::min<std::ptrdiff_t>(kNr, cols - j0), kNr, kc, pb);
}

MNEMO_GEMM_TARGET void PackBTrans(
    const float* b, std::ptrdiff_t ldb, std::ptrdiff_t cols, std::ptrdiff_t kc, float* pb) {
  // op(B)[p, j] = B[j, p] = b[j + p·ldb]: NR contiguous floats per p.
  for (std::ptrdiff_t j0 = 0; j0 < cols; j0 += kNr) {
    const std::ptrdiff_t nr = std::min<std::ptrdiff_t>(kNr, cols - j0);
    const float* src = b + j0;
    for (std::ptrdiff_t p = 0; p < kc; ++p, src += ldb, pb += kNr) {
      std::ptrdiff_t j = 0;
      for (; j < nr; ++j) pb[j] = src[j];
      for (; j < kNr; ++j) pb[j] = 0.0f;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The micro-kernel: acc = Σ_p pa[p·MR : p·MR + MR] ⊗ pb[p·NR : p·NR + NR] in registers, then
// C[0:mr, 0:nr] = acc (+ C when `accumulate`). The full tile is kV = kMrVectors vectors × kN = kNr
// columns; narrower instances (kV = 1, kN < kNr, reading the same packed layout with the full
// strides) serve the edge tiles, so that a 14-row or 14-column product does not pay for 32 or 24.
template <int kV, int kN>
MNEMO_GEMM_TARGET void MicroKernel(std::ptrdiff_t kc,
                                   const float* __restrict pa,
                                   const float* __restrict pb,
                                   float* __restrict c,
                                   std::ptrdiff_t ldc,
                                   std::ptrdiff_t mr,
                                   std::ptrdiff_t nr,
                                   bool accumulate) {
  typename Simd::V acc[kV][kN];
#pragma GCC unroll 16
  for (int j = 0; j < kN; ++j)
#pragma GCC unroll 4
    for (int v = 0; v < kV; ++v) acc[v][j] = Simd::Zero();
  for (std::ptrdiff_t p = 0; p < kc; ++p) {
    typename Simd::V av[kV];
#pragma GCC unroll 4
    for (int v = 0; v < kV; ++v) av[v] = Simd::Load(pa + v * Simd::kWidth);
#pragma GCC unroll 16
    for (int j = 0; j < kN; ++j) {
      const typename Simd::V bj = Simd::Set1(pb[j]);
#pragma GCC unroll 4
      for (int v = 0; v < kV; ++v) acc[v][j] = Simd::Fma(av[v], bj, acc[v][j]);
    }
    pa += kMr;
    pb += kNr;
  }
  if (mr == kV * Simd::kWidth && nr == kN) {
#pragma GCC unroll 16
    for (int j = 0; j < kN; ++j) {
      float* col = c + j * ldc;
#pragma GCC unroll 4
      for (int v = 0; v < kV; ++v) {
        float* dst = col + v * Simd::kWidth;
        Simd::Store(dst, accumulate ? Simd::Add(Simd::Load(dst), acc[v][j]) : acc[v][j]);
      }
    }
    return;
  }
#pragma GCC unroll 16
  for (int j = 0; j < kN; ++j) {
    if (j >= nr) break;
    float* col = c + j * ldc;
#pragma GCC unroll 4
    for (int v = 0; v < kV; ++v) {
      const std::ptrdiff_t left = mr - v * Simd::kWidth;
      float* dst = col + v * Simd::kWidth;
      if (left >= Simd::kWidth) {
        Simd::Store(dst, accumulate ? Simd::Add(Simd::Load(dst), acc[v][j]) : acc[v][j]);
      } else if (left > 0) {
        const int l = static_cast<int>(left);
        Simd::StoreFirst(dst,
                         accumulate ? Simd::Add(Simd::LoadFirst(dst, l), acc[v][j]) : acc[v][j], l);
      }
    }
  }
}

template <int kV>
MNEMO_GEMM_TARGET void MicroKernelForColumns(std::ptrdiff_t kc,
                                             const float* pa,
                                             const float* pb,
                                             float* c,
                                             std::ptrdiff_t ldc,
                                             std::ptrdiff_t mr,
                                             std::ptrdiff_t nr,
                                             bool accumulate) {
  constexpr int kHalf = (kNr + 1) / 2;
  if (nr <= 2)
    MicroKernel<kV, 2>(kc, pa, pb, c, ldc, mr, nr, accumulate);
  else if (nr <= kHalf)
    MicroKernel<kV, kHalf>(kc, pa, pb, c, ldc, mr, nr, accumulate);
  else
    MicroKernel<kV, kNr>(kc, pa, pb, c, ldc, mr, nr, accumulate);
}

// The tile C[0:mr, 0:nr], mr <= MR, nr <= NR, by the smallest instance that covers it.
MNEMO_GEMM_TARGET void MicroTile(std::ptrdiff_t kc,
                                 const float* pa,
                                 const float* pb,
                                 float* c,
                                 std::ptrdiff_t ldc,
                                 std::ptrdiff_t mr,
                                 std::ptrdiff_t nr,
                                 bool accumulate) {
  if (mr == kMr && nr == kNr)
    MicroKernel<kMrVectors, kNr>(kc, pa, pb, c, ldc, mr, nr, accumulate);
  else if (mr <= Simd::kWidth)
    MicroKernelForColumns<1>(kc, pa, pb, c, ldc, mr, nr, accumulate);
  else
    MicroKernelForColumns<kMrVectors>(kc, pa, pb, c, ldc, mr, nr, accumulate);
}

// ---------------------------------------------------------------------------------------------
// Matrix–vector products, no packing. y (length `rows`, stride incy) (+)= M x with M rows×cols
// column-major (stride ldm) and x (length cols, stride incx): the "axpy" form, vectorised along
// the contiguous columns of M, four columns per sweep of y.
MNEMO_GEMM_TARGET void GemvColumns(std::ptrdiff_t rows,
                                   std::ptrdiff_t cols,
                                   const float* m,
                                   std::ptrdiff_t ldm,
                                   const float* x,
                                   std::ptrdiff_t incx,
                                   float* y,
                                   std::ptrdiff_t incy,
                                   bool accumulate) {
  constexpr std::ptrdiff_t kW = Simd::kWidth;
  constexpr std::ptrdiff_t kRowBlock = 4 * kW;  // rows held in registers while sweeping columns
  for (std::ptrdiff_t i0 = 0; i0 < rows; i0 += kRowBlock) {
    const std::ptrdiff_t nrow = std::min(kRowBlock, rows - i0);
    typename Simd::V acc[4] = {Simd::Zero(), Simd::Zero(), Simd::Zero(), Simd::Zero()};
    if (nrow == kRowBlock) {
      for (std::ptrdiff_t p = 0; p < cols; ++p) {
        const float* col = m + p * ldm + i0;
        const typename Simd::V xp = Simd::Set1(x[p * incx]);
#pragma GCC unroll 4
        for (int v = 0; v < 4; ++v) acc[v] = Simd::Fma(Simd::Load(col + v * kW), xp, acc[v]);
      }
    } else {
      for (std::ptrdiff_t p = 0; p < cols; ++p) {
        const float* col = m + p * ldm + i0;
        const typename Simd::V xp = Simd::Set1(x[p * incx]);
        for (int v = 0; v < 4; ++v) {
          const std::ptrdiff_t left = nrow - v * kW;
          if (left <= 0) break;
          const typename Simd::V mv =
              left >= kW ? Simd::Load(col + v * kW) : Simd::LoadFirst(col + v * kW, int(left));
          acc[v] = Simd::Fma(mv, xp, acc[v]);
        }
      }
    }
    alignas(64) float out[kRowBlock];
    for (int v = 0; v < 4; ++v) Simd::Store(out + v * kW, acc[v]);
    float* yi = y + i0 * incy;
    for (std::ptrdiff_t i = 0; i < nrow; ++i)
      yi[i * incy] = accumulate ? yi[i * incy] + out[i] : out[i];
  }
}

// y (length `cols`, stride incy) (+)= Mᵀ x with M rows×cols column-major: one dot product per
// contiguous column, four columns at a time, each split over four accumulators.
MNEMO_GEMM_TARGET float Dot(std::ptrdiff_t len, const float* u, const float* x) {
  constexpr std::ptrdiff_t kW = Simd::kWidth;
  typename Simd::V acc[4] = {Simd::Zero(), Simd::Zero(), Simd::Zero(), Simd::Zero()};
  std::ptrdiff_t p = 0;
  for (; p + 4 * kW <= len; p += 4 * kW)
#pragma GCC unroll 4
    for (int v = 0; v < 4; ++v)
      acc[v] = Simd::Fma(Simd::Load(u + p + v * kW), Simd::Load(x + p + v * kW), acc[v]);
  for (; p + kW <= len; p += kW) acc[0] = Simd::Fma(Simd::Load(u + p), Simd::Load(x + p), acc[0]);
  if (p < len) {
    const int l = static_cast<int>(len - p);
    acc[1] = Simd::Fma(Simd::LoadFirst(u + p, l), Simd::LoadFirst(x + p, l), acc[1]);
  }
  return Simd::Sum(Simd::Add(Simd::Add(acc[0], acc[1]), Simd::Add(acc[2], acc[3])));
}

MNEMO_GEMM_TARGET void GemvDots(std::ptrdiff_t rows,
                                std::ptrdiff_t cols,
                                const float* m,
                                std::ptrdiff_t ldm,
                                const float* x,  // contiguous, length rows
                                float* y,
                                std::ptrdiff_t incy,
                                bool accumulate) {
  for (std::ptrdiff_t j = 0; j < cols; ++j) {
    const float d = Dot(rows, m + j * ldm, x);
    y[j * incy] = accumulate ? y[j * incy] + d : d;
  }
}

// ---------------------------------------------------------------------------------------------
// The driver.
MNEMO_GEMM_TARGET void BlockedGemm(const GemmArgs& g,
                                   const Blocking& blk,
                                   float* pack_a,
                                   float* pack_b) {
  for (std::ptrdiff_t jc = 0; jc < g.n; jc += blk.nc) {
    const std::ptrdiff_t nc = std::min(blk.nc, g.n - jc);
    for (std::ptrdiff_t pc = 0; pc < g.k; pc += blk.kc) {
      const std::ptrdiff_t kc = std::min(blk.kc, g.k - pc);
      const bool accumulate = g.accumulate || pc > 0;
      if (g.trans_b)
        PackBTrans(g.b + jc + pc * g.ldb, g.ldb, nc, kc, pack_b);
      else
        PackBNoTrans(g.b + pc + jc * g.ldb, g.ldb, nc, kc, pack_b);
      for (std::ptrdiff_t ic = 0; ic < g.m; ic += blk.mc) {
        const std::ptrdiff_t mc = std::min(blk.mc, g.m - ic);
        if (g.trans_a)
          PackATrans(g.a + pc + ic * g.lda, g.lda, mc, kc, pack_a);
        else
          PackANoTrans(g.a + ic + pc * g.lda, g.lda, mc, kc, pack_a);
        for (std::ptrdiff_t jr = 0; jr < nc; jr += kNr) {
          const std::ptrdiff_t nr = std::min<std::ptrdiff_t>(kNr, nc - jr);
          const float* pb = pack_b + jr * kc;
          for (std::ptrdiff_t ir = 0; ir < mc; ir += kMr) {
            const std::ptrdiff_t mr = std::min(kMr, mc - ir);
            MicroTile(kc, pack_a + ir * kc, pb, g.c + (ic + ir) + (jc + jr) * g.ldc, g.ldc, mr, nr,
                      accumulate);
          }
        }
      }
    }
  }
}

// Matrix–vector shapes: C is one column (n = 1) or one row (m = 1).
MNEMO_GEMM_TARGET void Gemv(const GemmArgs& g, float* scratch) {
  if (g.n == 1) {
    // c[0:m] (+)= op(A) x, x = op(B)[:, 0]: contiguous when B is k×1 (no trans), stride ldb
    // when B is 1×k (trans).
    const float* x = g.b;
    const std::ptrdiff_t incx = g.trans_b ? g.ldb : 1;
    if (!g.trans_a) {
      GemvColumns(g.m, g.k, g.a, g.lda, x, incx, g.c, 1, g.accumulate);
    } else {
      if (incx != 1) {
        for (std::ptrdiff_t p = 0; p < g.k; ++p) scratch[p] = x[p * incx];
        x = scratch;
      }
      GemvDots(g.k, g.m, g.a, g.lda, x, g.c, 1, g.accumulate);  // c_i = A[:, i] · x
    }
    return;
  }
  // m == 1: c[0, 0:n] (+)= op(B)ᵀ a, a = op(A)[0, :]: contiguous when A is k×1 (trans), stride
  // lda when A is 1×k (no trans). C's row has stride ldc.
  const float* x = g.a;
  const std::ptrdiff_t incx = g.trans_a ? 1 : g.lda;
  if (g.trans_b) {
    GemvColumns(g.n, g.k, g.b, g.ldb, x, incx, g.c, g.ldc, g.accumulate);  // B is n×k
  } else {
    if (incx != 1) {
      for (std::ptrdiff_t p = 0; p < g.k; ++p) scratch[p] = x[p * incx];
      x = scratch;
    }
    GemvDots(g.k, g.n, g.b, g.ldb, x, g.c, g.ldc, g.accumulate);  // c_j = B[:, j] · a
  }
}
