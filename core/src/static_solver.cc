// Tangent stiffness assembly and sparse solution for solver="newton".
#include "static_solver.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>

namespace myodem {

void TangentAssembler::begin(std::span<const std::int32_t> slot, std::span<const double> prescribed_move) {
  slot_ = slot;
  move_ = prescribed_move;
  std::size_t free = 0;
  for (std::int32_t s : slot) free += s >= 0 ? 1 : 0;
  dofs_ = 3 * free;
  rows_.clear();
  cols_.clear();
  values_.clear();
  rhs_.assign(dofs_, 0.0);
  // every diagonal entry exists, so that the solver can shift it
  for (std::size_t d = 0; d < dofs_; ++d) {
    rows_.push_back(static_cast<std::int32_t>(d));
    cols_.push_back(static_cast<std::int32_t>(d));
    values_.push_back(0.0);
  }
}

// adds sign * k, the block of rows of free slot a and columns of free slot b
// (and, implicitly, its transpose at (b, a)), to the lower triangle
void TangentAssembler::add_symmetric_block(std::int32_t a, std::int32_t b, const double k[9], double sign) {
  const std::int32_t ra = 3 * a, rb = 3 * b;
  if (a == b) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c <= r; ++c) {
        rows_.push_back(ra + r);
        cols_.push_back(ra + c);
        values_.push_back(sign * k[3 * r + c]);
      }
  } else if (a > b) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        rows_.push_back(ra + r);
        cols_.push_back(rb + c);
        values_.push_back(sign * k[3 * r + c]);
      }
  } else {
    // the lower counterpart is block (b, a) = k^T
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        rows_.push_back(rb + r);
        cols_.push_back(ra + c);
        values_.push_back(sign * k[3 * c + r]);
      }
  }
}

// rhs of free slot a -= sign * k * du_p (k: rows of a, columns of element p;
// transposed if `transpose`)
void TangentAssembler::add_coupling(std::int32_t a, Index p, const double k[9], double sign, bool transpose) {
  const double* du = &move_[3 * static_cast<std::size_t>(p)];
  if (du[0] == 0.0 && du[1] == 0.0 && du[2] == 0.0) return;
  for (int r = 0; r < 3; ++r) {
    double sum = 0.0;
    for (int c = 0; c < 3; ++c) sum += (transpose ? k[3 * c + r] : k[3 * r + c]) * du[c];
    rhs_[3 * static_cast<std::size_t>(a) + r] -= sign * sum;
  }
}

namespace {
// the 3x3 block of a central pair: axial u u^T + lateral I (axial = slope - F/l,
// lateral = F/l along and across u)
void central_pair_block(double axial, double lateral, double ux, double uy, double uz, double k[9]) {
  const double u[3] = {ux, uy, uz};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) k[3 * r + c] = axial * u[r] * u[c] + (r == c ? lateral : 0.0);
}
}  // namespace

void TangentAssembler::add_central_pair(Index i, Index j, double slope, double force, double length, double ux,
                                        double uy, double uz) {
  // positive part only (a Hessian modification): a compressed pair's
  // negative lateral stiffness and a falling force/length branch dropped
  const double lateral = positive_part_ ? std::max(force / length, 0.0) : force / length;
  const double axial = (positive_part_ ? std::max(slope, 0.0) : slope) - lateral;
  double k[9];
  central_pair_block(axial, lateral, ux, uy, uz, k);
  const std::int32_t a = slot_[i], b = slot_[j];
  if (a >= 0) add_symmetric_block(a, a, k, 1.0);
  if (b >= 0) add_symmetric_block(b, b, k, 1.0);
  if (a >= 0 && b >= 0) add_symmetric_block(a, b, k, -1.0);
  // block (i, j) = -k: rhs_i -= -k du_j
  if (a >= 0 && b < 0) add_coupling(a, j, k, -1.0, false);
  if (b >= 0 && a < 0) add_coupling(b, i, k, -1.0, false);
}

namespace {
// max over the rows of sum_c |k_rc|
double largest_row_sum(const double k[9]) {
  double best = 0.0;
  for (int r = 0; r < 3; ++r)
    best = std::max(best, std::abs(k[3 * r]) + std::abs(k[3 * r + 1]) + std::abs(k[3 * r + 2]));
  return best;
}
}  // namespace

void RowSumStiffness::add_central_pair(Index i, Index j, double slope, double force, double length, double ux,
                                       double uy, double uz) {
  const double lateral = force / length;
  double k[9];
  central_pair_block(slope - lateral, lateral, ux, uy, uz, k);
  // the block sits on the diagonal and, with the opposite sign, off it
  const double bound = 2.0 * largest_row_sum(k);
  row_sum_[i] += bound;
  row_sum_[j] += bound;
}

void RowSumStiffness::add_block(Index i, Index, const double k[9]) { row_sum_[i] += largest_row_sum(k); }

void TangentAssembler::add_block(Index i, Index j, const double k[9]) {
  const std::int32_t a = slot_[i], b = slot_[j];
  if (a < 0) return;  // a prescribed row: not solved for
  if (i == j) {
    // the lower part of the (symmetric) diagonal block
    const double sym[9] = {k[0], 0.5 * (k[1] + k[3]), 0.5 * (k[2] + k[6]), 0.5 * (k[1] + k[3]), k[4],
                           0.5 * (k[5] + k[7]), 0.5 * (k[2] + k[6]), 0.5 * (k[5] + k[7]), k[8]};
    add_symmetric_block(a, a, sym, 1.0);
  } else if (b < 0) {
    add_coupling(a, j, k, 1.0, false);
  } else if (a > b) {
    // (j, i) = k^T comes too and is skipped: one triangle is enough
    add_symmetric_block(a, b, k, 1.0);
  }
}

struct TangentSolver::Impl {
  using Matrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
  Matrix matrix;
  Eigen::SimplicialLDLT<Matrix, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt;
  std::vector<int> outer, inner;  // the pattern last analysed
  std::vector<Eigen::Triplet<double, int>> triplets;
};

TangentSolver::TangentSolver() : impl_(std::make_unique<Impl>()) {}
TangentSolver::~TangentSolver() = default;

bool TangentSolver::solve(const TangentAssembler& assembled, std::span<const double> rhs, std::span<double> solution,
                          double shift) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const int n = static_cast<int>(assembled.free_dofs());
  const auto& rows = assembled.rows();
  const auto& cols = assembled.cols();
  const auto& values = assembled.values();
  m.triplets.resize(rows.size());
  for (std::size_t e = 0; e < rows.size(); ++e) m.triplets[e] = {rows[e], cols[e], values[e]};
  m.matrix.resize(n, n);
  m.matrix.setFromTriplets(m.triplets.begin(), m.triplets.end());
  m.matrix.makeCompressed();
  // a diagonal shift of 1e-9 of each entry's own diagonal plus 1e-9 of the
  // mean diagonal: it changes the iteration matrix, not the equilibrium
  double mean = 0.0;
  for (int d = 0; d < n; ++d) mean += std::abs(m.matrix.coeff(d, d));
  mean = n > 0 ? mean / n : 0.0;
  for (int d = 0; d < n; ++d) {
    double& diagonal = m.matrix.coeffRef(d, d);
    diagonal += (1e-9 + shift) * std::abs(diagonal) + 1e-9 * mean;
  }
  const int* outer = m.matrix.outerIndexPtr();
  const int* inner = m.matrix.innerIndexPtr();
  const std::size_t nnz = static_cast<std::size_t>(m.matrix.nonZeros());
  const bool same_pattern = m.outer.size() == static_cast<std::size_t>(n) + 1 && m.inner.size() == nnz &&
                            std::equal(m.outer.begin(), m.outer.end(), outer) &&
                            std::equal(m.inner.begin(), m.inner.end(), inner);
  if (!same_pattern) {
    m.ldlt.analyzePattern(m.matrix);
    m.outer.assign(outer, outer + n + 1);
    m.inner.assign(inner, inner + nnz);
    ++analyses_;
  }
  m.ldlt.factorize(m.matrix);
  ++factorizations_;
  bool ok = m.ldlt.info() == Eigen::Success;
  if (ok) {
    Eigen::Map<const Eigen::VectorXd> b(rhs.data(), n);
    Eigen::Map<Eigen::VectorXd> x(solution.data(), n);
    x = m.ldlt.solve(b);
    ok = m.ldlt.info() == Eigen::Success && x.allFinite();
  }
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ok;
}

std::size_t TangentSolver::negative_pivots() const {
  // pivots of rounding size (a direction with no stiffness) do not count
  const auto d = impl_->ldlt.vectorD();
  const double floor = 1e-10 * (d.size() ? d.cwiseAbs().maxCoeff() : 0.0);
  std::size_t count = 0;
  for (Eigen::Index k = 0; k < d.size(); ++k) count += d[k] < -floor ? 1 : 0;
  return count;
}

}  // namespace myodem
