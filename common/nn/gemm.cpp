#include "common/nn/gemm.h"

#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "common/log.h"

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace swarm::nn {
namespace {

using Index = Eigen::Index;

// What c starts from: its own values, zero, or the bias in every column.
enum class Init { kAccumulate, kOverwrite, kBias };

struct Product {
  Index m, n, k;
  const float* a;
  Index lda;
  bool transpose_a;
  const float* b;
  Index ldb;
  bool transpose_b;
  float* c;
  Index ldc;
  Init init;
  const float* bias;  // m floats when init == kBias
};

// ---- Eigen's kernel, with packing buffers that persist ----

// Eigen's blocking description, pointed at our buffers instead of per-call ones.
class FixedBlocking : public Eigen::internal::level3_blocking<float, float> {
 public:
  FixedBlocking(Index mc, Index nc, Index kc, float* block_a, float* block_b) {
    m_mc = mc;
    m_nc = nc;
    m_kc = kc;
    m_blockA = block_a;
    m_blockB = block_b;
  }
};

struct EigenBuffers {
  Vector a;
  Vector b;
};

EigenBuffers& EigenThreadBuffers() {
  static thread_local EigenBuffers buffers;
  return buffers;
}

template <int LhsOrder, int RhsOrder>
void EigenBlocked(const Product& p) {
  Index kc = p.k, mc = p.m, nc = p.n;
  Eigen::internal::computeProductBlockingSizes<float, float, 1>(kc, mc, nc, Index(1));
  EigenBuffers& buffers = EigenThreadBuffers();
  if (buffers.a.size() < mc * kc) buffers.a.resize(mc * kc);
  if (buffers.b.size() < kc * nc) buffers.b.resize(kc * nc);
  FixedBlocking blocking(mc, nc, kc, buffers.a.data(), buffers.b.data());
  using Kernel =
      Eigen::internal::general_matrix_matrix_product<Index, float, LhsOrder, false, float, RhsOrder,
                                                     false, Eigen::ColMajor, 1>;
  Kernel::run(p.m, p.n, p.k, p.a, p.lda, p.b, p.ldb, p.c, 1, p.ldc, 1.0f, blocking);
}

template <class A, class B>
void EigenExpression(const A& a, const B& b, Eigen::Map<Matrix, 0, Eigen::OuterStride<>>& c) {
  c.noalias() += a * b;
}

// c += op(a) op(b) after c's initialisation. Matrix-vector and tiny products use Eigen's
// GEMV and coefficient-based paths, which keep their temporaries on the stack.
void EigenProduct(const Product& p) {
  Eigen::Map<Matrix, 0, Eigen::OuterStride<>> c(p.c, p.m, p.n, Eigen::OuterStride<>(p.ldc));
  if (p.init == Init::kOverwrite) c.setZero();
  if (p.init == Init::kBias) c.colwise() = Eigen::Map<const Vector>(p.bias, p.m);
  using ConstMap = Eigen::Map<const Matrix, 0, Eigen::OuterStride<>>;
  const ConstMap a(p.a, p.transpose_a ? p.k : p.m, p.transpose_a ? p.m : p.k,
                   Eigen::OuterStride<>(p.lda));
  const ConstMap b(p.b, p.transpose_b ? p.n : p.k, p.transpose_b ? p.k : p.n,
                   Eigen::OuterStride<>(p.ldb));
  constexpr int kCol = Eigen::ColMajor, kRow = Eigen::RowMajor;
  const bool ta = p.transpose_a, tb = p.transpose_b;
  if (p.m == 1 || p.n == 1 || p.m + p.n + p.k < 20) {
    if (!ta && !tb) EigenExpression(a, b, c);
    if (!ta && tb) EigenExpression(a, b.transpose(), c);
    if (ta && !tb) EigenExpression(a.transpose(), b, c);
    if (ta && tb) EigenExpression(a.transpose(), b.transpose(), c);
    return;
  }
  // op(x) = x^T of a column-major x is x read as row-major, with the same stride.
  if (!ta && !tb) EigenBlocked<kCol, kCol>(p);
  if (!ta && tb) EigenBlocked<kCol, kRow>(p);
  if (ta && !tb) EigenBlocked<kRow, kCol>(p);
  if (ta && tb) EigenBlocked<kRow, kRow>(p);
}

// ---- our AVX-512 kernel ----

#if defined(__AVX512F__)
namespace avx512 {

constexpr int kMr = 32;       // tile rows: two zmm
constexpr int kNr = 12;       // tile columns: 24 accumulators, leaving 8 registers
constexpr Index kKc = 256;    // depth of one pass (a 32 x kKc panel of op(a) is 32 KiB)
constexpr Index kMc = 256;    // rows of op(a) packed at once (256 KiB, in L2)
constexpr Index kNc = 264;    // columns of a packed op(b), a multiple of kNr
constexpr int kMinRows = 16;  // fewer rows waste most of a 32-row tile: Eigen does better

// The kernel's aligned loads of packed op(a) need Eigen's 64-byte aligned storage.
static_assert(EIGEN_MAX_ALIGN_BYTES >= 64, "packed panels must be 64-byte aligned");

struct Buffers {
  Vector a = Vector(kMc * kKc);
  Vector b = Vector(kKc * kNc);
};

Buffers& ThreadBuffers() {
  static thread_local Buffers buffers;
  return buffers;
}

inline __mmask16 Mask(Index lanes) {
  return lanes >= 16 ? __mmask16(0xFFFF) : lanes <= 0 ? __mmask16(0) : __mmask16((1u << lanes) - 1);
}

// Rows [i0, i0 + mc) and depth [k0, k0 + kc) of op(a) as kMr-row panels, each stored
// k-major (kMr floats per k), rows past mc zero.
void PackA(const Product& p, Index i0, Index mc, Index k0, Index kc, float* out) {
  for (Index ir = 0; ir < mc; ir += kMr) {
    const Index mr = std::min<Index>(kMr, mc - ir);
    float* panel = out + ir * kc;
    if (!p.transpose_a) {
      const __mmask16 m0 = Mask(mr), m1 = Mask(mr - 16);
      for (Index k = 0; k < kc; ++k) {
        const float* src = p.a + (i0 + ir) + (k0 + k) * p.lda;
        _mm512_store_ps(panel + k * kMr, _mm512_maskz_loadu_ps(m0, src));
        _mm512_store_ps(panel + k * kMr + 16, _mm512_maskz_loadu_ps(m1, src + 16));
      }
    } else {
      // op(a)(i, k) = a(k, i): each row of the panel is a contiguous column of a.
      for (Index i = 0; i < kMr; ++i) {
        if (i < mr) {
          const float* src = p.a + k0 + (i0 + ir + i) * p.lda;
          for (Index k = 0; k < kc; ++k) panel[k * kMr + i] = src[k];
        } else {
          for (Index k = 0; k < kc; ++k) panel[k * kMr + i] = 0.0f;
        }
      }
    }
  }
}

// Columns [j0, j0 + nc) of op(b) = b^T as kNr-column panels, k-major (kNr floats per k):
// op(b)(k, j) = b(j, k), so each k's kNr values are contiguous in b.
void PackTransposedB(const Product& p, Index k0, Index kc, Index j0, Index nc, float* out) {
  for (Index jr = 0; jr < nc; jr += kNr) {
    const __mmask16 valid = Mask(std::min<Index>(kNr, nc - jr));
    const __mmask16 tile = Mask(kNr);
    float* panel = out + jr * kc;
    for (Index k = 0; k < kc; ++k)
      _mm512_mask_storeu_ps(panel + k * kNr, tile,
                            _mm512_maskz_loadu_ps(valid, p.b + (j0 + jr) + (k0 + k) * p.ldb));
  }
}

// One kMr x kNr tile of c from a packed op(a) panel and kNr columns of op(b): packed
// (b_packed[k * kNr + j]) or read in place (b_columns[j][k]). Only mr rows and nr columns
// are written; overwrite (or bias) replaces c instead of adding to it.
template <bool kPackedB>
inline void Tile(Index kc, const float* a, const float* b_packed, const float* const* b_columns,
                 float* c, Index ldc, Index mr, Index nr, bool overwrite, const float* bias) {
  const __mmask16 m0 = Mask(mr), m1 = Mask(mr - 16);
  __m512 acc0[kNr], acc1[kNr];
  const __m512 init0 = bias != nullptr ? _mm512_maskz_loadu_ps(m0, bias) : _mm512_setzero_ps();
  const __m512 init1 = bias != nullptr ? _mm512_maskz_loadu_ps(m1, bias + 16) : _mm512_setzero_ps();
#pragma GCC unroll 12
  for (int j = 0; j < kNr; ++j) {
    acc0[j] = init0;
    acc1[j] = init1;
  }
  const float* columns[kNr];
  if (!kPackedB)
    for (int j = 0; j < kNr; ++j) columns[j] = b_columns[j];
  for (Index k = 0; k < kc; ++k) {
    const __m512 a0 = _mm512_load_ps(a + k * kMr), a1 = _mm512_load_ps(a + k * kMr + 16);
#pragma GCC unroll 12
    for (int j = 0; j < kNr; ++j) {
      const __m512 bj = _mm512_set1_ps(kPackedB ? b_packed[k * kNr + j] : columns[j][k]);
      acc0[j] = _mm512_fmadd_ps(a0, bj, acc0[j]);
      acc1[j] = _mm512_fmadd_ps(a1, bj, acc1[j]);
    }
  }
#pragma GCC unroll 12
  for (int j = 0; j < kNr; ++j) {
    if (j >= nr) break;
    float* cj = c + j * ldc;
    if (overwrite) {
      _mm512_mask_storeu_ps(cj, m0, acc0[j]);
      _mm512_mask_storeu_ps(cj + 16, m1, acc1[j]);
    } else {
      _mm512_mask_storeu_ps(cj, m0, _mm512_add_ps(_mm512_maskz_loadu_ps(m0, cj), acc0[j]));
      _mm512_mask_storeu_ps(cj + 16, m1,
                            _mm512_add_ps(_mm512_maskz_loadu_ps(m1, cj + 16), acc1[j]));
    }
  }
}

void Run(const Product& p) {
  Buffers& buffers = ThreadBuffers();
  // A packed op(b) holds at most kNc columns; b read in place needs no column blocking.
  const Index column_block = p.transpose_b ? kNc : p.n;
  for (Index jc = 0; jc < p.n; jc += column_block) {
    const Index nc = std::min(column_block, p.n - jc);
    for (Index pc = 0; pc < p.k; pc += kKc) {
      const Index kc = std::min(kKc, p.k - pc);
      const bool first = pc == 0;
      const bool overwrite = first && p.init != Init::kAccumulate;
      if (p.transpose_b) PackTransposedB(p, pc, kc, jc, nc, buffers.b.data());
      for (Index ic = 0; ic < p.m; ic += kMc) {
        const Index mc = std::min(kMc, p.m - ic);
        PackA(p, ic, mc, pc, kc, buffers.a.data());
        for (Index jr = 0; jr < nc; jr += kNr) {
          const Index nr = std::min<Index>(kNr, nc - jr);
          const float* columns[kNr];
          if (!p.transpose_b)  // columns past nr repeat the last one; they are not stored
            for (int j = 0; j < kNr; ++j)
              columns[j] = p.b + pc + (jc + jr + std::min<Index>(j, nr - 1)) * p.ldb;
          for (Index ir = 0; ir < mc; ir += kMr) {
            const Index row = ic + ir;
            float* c = p.c + row + (jc + jr) * p.ldc;
            const Index mr = std::min<Index>(kMr, mc - ir);
            const float* bias =
                first && p.init == Init::kBias ? p.bias + row : static_cast<const float*>(nullptr);
            if (p.transpose_b) {
              Tile<true>(kc, buffers.a.data() + ir * kc, buffers.b.data() + jr * kc, nullptr, c,
                         p.ldc, mr, nr, overwrite, bias);
            } else {
              Tile<false>(kc, buffers.a.data() + ir * kc, nullptr, columns, c, p.ldc, mr, nr,
                          overwrite, bias);
            }
          }
        }
      }
    }
  }
}

}  // namespace avx512
#endif  // __AVX512F__

void Multiply(const Product& p) {
  if (p.m == 0 || p.n == 0) return;
  if (p.k == 0) {
    Eigen::Map<Matrix, 0, Eigen::OuterStride<>> c(p.c, p.m, p.n, Eigen::OuterStride<>(p.ldc));
    if (p.init == Init::kOverwrite) c.setZero();
    if (p.init == Init::kBias) c.colwise() = Eigen::Map<const Vector>(p.bias, p.m);
    return;
  }
#if defined(__AVX512F__)
  if (p.m >= avx512::kMinRows && p.n >= 2) {
    avx512::Run(p);
    return;
  }
#endif
  EigenProduct(p);
}

// A mismatch would write past c: a programming error, stopped in every build type.
void CheckShapes(Index m, Index k, Index b_rows, Index n, Index c_rows, Index c_cols) {
  if (b_rows == k && c_rows == m && c_cols == n) return;
  log::Fatal(fmt::format("swarm::nn::Gemm: {}x{} times {}x{} into {}x{}", m, k, b_rows, n, c_rows,
                         c_cols));
}

}  // namespace

void Gemm(const Eigen::Ref<const Matrix>& a, bool transpose_a, const Eigen::Ref<const Matrix>& b,
          bool transpose_b, bool accumulate, Eigen::Ref<Matrix> c) {
  const Index m = transpose_a ? a.cols() : a.rows();
  const Index k = transpose_a ? a.rows() : a.cols();
  const Index n = transpose_b ? b.rows() : b.cols();
  CheckShapes(m, k, transpose_b ? b.cols() : b.rows(), n, c.rows(), c.cols());
  Multiply(Product{m, n, k, a.data(), a.outerStride(), transpose_a, b.data(), b.outerStride(),
                   transpose_b, c.data(), c.outerStride(),
                   accumulate ? Init::kAccumulate : Init::kOverwrite, nullptr});
}

void GemmBias(const Eigen::Ref<const Matrix>& a, const Eigen::Ref<const Matrix>& b,
              const Eigen::Ref<const Vector>& bias, Eigen::Ref<Matrix> c) {
  CheckShapes(a.rows(), a.cols(), b.rows(), b.cols(), c.rows(), c.cols());
  if (bias.size() != a.rows()) {
    log::Fatal(fmt::format("swarm::nn::GemmBias: bias of {} for {} rows", bias.size(), a.rows()));
  }
  Multiply(Product{a.rows(), b.cols(), a.cols(), a.data(), a.outerStride(), false, b.data(),
                   b.outerStride(), false, c.data(), c.outerStride(), Init::kBias, bias.data()});
}

}  // namespace swarm::nn
