// Solves A x = b for a small fixed-size square A (N ≤ 10) by LU with partial pivoting, for the
// model's Newton steps, the baselines' decoupling and compensation, and the ENMPC gain
// constants (docs/method.md §2.1, §5.1, §6).
//
// Why not Eigen's PartialPivLU: each instantiation of it brings the blocked LU, permutation
// matrices and triangular solvers into the compile, and a program flying all three controllers
// instantiates five sizes (docs/performance.md, "Compile time").
//
// The arithmetic is Eigen 3.4's for fixed sizes, operation for operation, so every result is
// bit for bit the one PartialPivLU(A).solve(b) gives (tests/model/test_small_numerics.cpp checks
// this for the sizes the library uses, on random and on singular matrices, with the default
// x86-64 flags):
//  - factorisation (Doolittle, in place): for k = 0..N−2, the pivot is the first row i ≥ k of
//    largest |a_ik|; when it is nonzero the rows are swapped and a_ik /= a_kk below it; then,
//    pivot zero or not, a_ij −= a_ik a_kj on the trailing block;
//  - solve: the row swaps applied to b in order; then L y = b (unit diagonal) and U x = y, each
//    entry minus the dot product of its row with the entries already solved, the dot product
//    summed by halves (Σ of the first ⌊n/2⌋ terms + Σ of the rest, recursively), and for U a
//    division by the diagonal.
// A zero pivot is not refused: as with Eigen the result is then non-finite, and the callers check
// singularity themselves (a determinant ratio) or the result's finiteness.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>

namespace helicontrol {

namespace small_lu_detail {

/// Σ v[0..Len) summed by halves, as Eigen's unrolled reductions do.
template <int Len, typename S> S halving_sum(const S* v) noexcept {
  if constexpr (Len == 1) {
    return v[0];
  } else {
    return halving_sum<Len / 2>(v) + halving_sum<Len - Len / 2>(v + Len / 2);
  }
}

/// b_d −= Σ_(k in [start, start + Len)) m(d, k) b_k, the products formed first, summed by halves.
template <int Len, int N, typename S>
void subtract_row_dot(const Eigen::Matrix<S, N, N>& m, int d, int start, Eigen::Matrix<S, N, 1>* b) noexcept {
  if constexpr (Len > 0) {
    std::array<S, Len> prod;
    for (int k = 0; k < Len; ++k) prod[static_cast<std::size_t>(k)] = m(d, start + k) * (*b)(start + k);
    (*b)(d) -= halving_sum<Len>(prod.data());
  }
}

template <int I, int N, typename S>
void forward_unit_lower(const Eigen::Matrix<S, N, N>& lu, Eigen::Matrix<S, N, 1>* b) noexcept {
  if constexpr (I < N) {
    subtract_row_dot<I>(lu, I, 0, b);  // y_I = b_I − Σ_(k<I) l_Ik y_k
    forward_unit_lower<I + 1>(lu, b);
  }
}

template <int Loop, int N, typename S>
void backward_upper(const Eigen::Matrix<S, N, N>& lu, Eigen::Matrix<S, N, 1>* b) noexcept {
  if constexpr (Loop < N) {
    constexpr int d = N - Loop - 1;
    subtract_row_dot<Loop>(lu, d, d + 1, b);  // x_d = (y_d − Σ_(k>d) u_dk x_k) / u_dd
    (*b)(d) /= lu(d, d);
    backward_upper<Loop + 1>(lu, b);
  }
}

}  // namespace small_lu_detail

/// The in-place factorisation P A = L U of a small square matrix (see the file comment).
template <typename S, int N> struct SmallLu {
  static_assert(N >= 1 && N <= 10, "SmallLu: 1 <= N <= 10");
  Eigen::Matrix<S, N, N> lu;    ///< L below the diagonal (unit diagonal implied), U on and above
  std::array<int, N> swap_with;  ///< row k was swapped with row swap_with[k] >= k, in order k = 0..N−1

  explicit SmallLu(const Eigen::Matrix<S, N, N>& a) noexcept : lu(a) {
    for (int k = 0; k + 1 < N; ++k) {
      int pivot = k;
      S biggest = std::abs(lu(k, k));
      for (int i = k + 1; i < N; ++i) {
        const S v = std::abs(lu(i, k));
        if (v > biggest) {
          biggest = v;
          pivot = i;
        }
      }
      swap_with[static_cast<std::size_t>(k)] = pivot;
      if (biggest != S(0)) {
        if (pivot != k) lu.row(k).swap(lu.row(pivot));
        for (int i = k + 1; i < N; ++i) lu(i, k) /= lu(k, k);
      }
      for (int j = k + 1; j < N; ++j)
        for (int i = k + 1; i < N; ++i) lu(i, j) -= lu(i, k) * lu(k, j);
    }
    swap_with[static_cast<std::size_t>(N - 1)] = N - 1;
  }

  /// x with A x = b (bit for bit PartialPivLU(A).solve(b): Eigen unrolls its triangular solves
  /// for fixed sizes up to 8, and so does this).
  Eigen::Matrix<S, N, 1> solve(const Eigen::Matrix<S, N, 1>& b) const noexcept {
    Eigen::Matrix<S, N, 1> x = b;
    for (int k = 0; k < N; ++k) {
      const int p = swap_with[static_cast<std::size_t>(k)];
      if (p != k) std::swap(x(k), x(p));
    }
    small_lu_detail::forward_unit_lower<0>(lu, &x);
    small_lu_detail::backward_upper<0>(lu, &x);
    return x;
  }

  /// X with A X = B, a matrix right-hand side (defined below).
  template <int M> Eigen::Matrix<S, N, M> solve_columns(const Eigen::Matrix<S, N, M>& b) const noexcept;
};

/// X with A X = B for an N×M right-hand side, as Eigen solves a matrix right-hand side: column
/// by column, L's columns subtracted in turn (x_r −= x_i l_ri, r > i), then U's from the last
/// (x_i *= 1/u_ii, x_r −= x_i u_ri, r < i). Bit for bit PartialPivLU(A).solve(B) for N ≤ 4
/// (one panel of Eigen's blocked triangular solver); for larger N Eigen blocks the update and
/// the last bits may differ.
template <typename S, int N>
template <int M>
Eigen::Matrix<S, N, M> SmallLu<S, N>::solve_columns(const Eigen::Matrix<S, N, M>& b) const noexcept {
  Eigen::Matrix<S, N, M> x = b;
  for (int k = 0; k < N; ++k) {
    const int p = swap_with[static_cast<std::size_t>(k)];
    if (p != k) x.row(k).swap(x.row(p));
  }
  for (int j = 0; j < M; ++j) {
    for (int i = 0; i < N; ++i) {
      const S xi = x(i, j);
      for (int r = i + 1; r < N; ++r) x(r, j) -= xi * lu(r, i);
    }
    for (int i = N - 1; i >= 0; --i) {
      const S xi = (x(i, j) *= S(1) / lu(i, i));
      for (int r = 0; r < i; ++r) x(r, j) -= xi * lu(r, i);
    }
  }
  return x;
}

/// det A of a 3×3, as Eigen's determinant() computes it (expansion along the first row, the same
/// products in the same order), so that no Eigen/LU is needed for it.
template <typename S> S determinant(const Eigen::Matrix<S, 3, 3>& m) noexcept {
  auto term = [&m](int a, int b, int c) { return m(0, a) * (m(1, b) * m(2, c) - m(1, c) * m(2, b)); };
  return term(0, 1, 2) - term(1, 0, 2) + term(2, 0, 1);
}

/// det A of a 4×4, as Eigen's determinant() computes it (2×2 minors of the first two columns,
/// then the cofactors of the last column; a*b + c written out as Eigen's scalar pmadd does).
template <typename S> S determinant(const Eigen::Matrix<S, 4, 4>& m) noexcept {
  auto det2 = [&m](int i0, int i1) { return m(i0, 0) * m(i1, 1) - m(i1, 0) * m(i0, 1); };
  auto det3 = [&m](int i0, S d0, int i1, S d1, int i2, S d2) {
    return m(i0, 2) * d0 + (-m(i1, 2) * d1 + m(i2, 2) * d2);
  };
  const S d2_01 = det2(0, 1), d2_02 = det2(0, 2), d2_03 = det2(0, 3);
  const S d2_12 = det2(1, 2), d2_13 = det2(1, 3), d2_23 = det2(2, 3);
  const S d3_0 = det3(1, d2_23, 2, d2_13, 3, d2_12);
  const S d3_1 = det3(0, d2_23, 2, d2_03, 3, d2_02);
  const S d3_2 = det3(0, d2_13, 1, d2_03, 3, d2_01);
  const S d3_3 = det3(0, d2_12, 1, d2_02, 2, d2_01);
  return (-m(0, 3) * d3_0 + m(1, 3) * d3_1) + (-m(2, 3) * d3_2 + m(3, 3) * d3_3);
}

/// x with A x = b, for a small square A (LU with partial pivoting; see the file comment).
template <typename S, int N>
Eigen::Matrix<S, N, 1> lu_solve(const Eigen::Matrix<S, N, N>& a, const Eigen::Matrix<S, N, 1>& b) noexcept {
  return SmallLu<S, N>(a).solve(b);
}

}  // namespace helicontrol
