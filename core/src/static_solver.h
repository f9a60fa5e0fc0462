// The linear algebra of solver="newton": the tangent stiffness of the free
// elements, assembled from the plugins' add_tangent(), and its solution by a
// sparse LDL^T factorisation (Eigen, AMD ordering).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "myodem/plugin.h"

namespace myodem {

// Collects K = -df/dx restricted to the free degrees of freedom (3 per free
// element), lower triangle, and the right-hand side correction -K_fp du_p of
// the prescribed displacements du_p.
class TangentAssembler final : public TangentStiffness {
 public:
  // slot[i] = index of element i among the free elements, or -1 if it is
  // prescribed; prescribed_move = 3 per element, the prescribed displacement
  // (zero for free elements). Clears what was assembled.
  void begin(std::span<const std::int32_t> slot, std::span<const double> prescribed_move);
  // With `on`, add_central_pair keeps only the positive part of each pair's
  // stiffness (max(slope, 0) along the pair, max(F/l, 0) across it): the
  // sum is then positive semi-definite.
  void set_positive_part(bool on) { positive_part_ = on; }

  void add_central_pair(Index i, Index j, double slope, double force, double length, double ux, double uy,
                        double uz) override;
  void add_block(Index i, Index j, const double k[9]) override;

  std::size_t free_dofs() const { return dofs_; }
  // row, column (row >= column) and value of each entry, duplicates summed later
  const std::vector<std::int32_t>& rows() const { return rows_; }
  const std::vector<std::int32_t>& cols() const { return cols_; }
  const std::vector<double>& values() const { return values_; }
  // rhs_correction()[d] = -(K_fp du_p)[d]
  const std::vector<double>& rhs_correction() const { return rhs_; }

 private:
  void add_symmetric_block(std::int32_t a, std::int32_t b, const double k[9], double sign);
  void add_coupling(std::int32_t free_slot, Index prescribed, const double k[9], double sign, bool transpose);

  std::span<const std::int32_t> slot_;
  std::span<const double> move_;
  std::size_t dofs_ = 0;
  std::vector<std::int32_t> rows_, cols_;
  std::vector<double> values_;
  std::vector<double> rhs_;
  bool positive_part_ = false;
};

// Gershgorin row sums of the tangent stiffness, per element: row_sum()[i] =
// max over the element's 3 rows of sum_j |K_rj| (N/m), an upper bound of
// what element i can feel. The fictitious masses of solver="relax".
class RowSumStiffness final : public TangentStiffness {
 public:
  void begin(std::size_t elements) { row_sum_.assign(elements, 0.0); }
  void add_central_pair(Index i, Index j, double slope, double force, double length, double ux, double uy,
                        double uz) override;
  void add_block(Index i, Index j, const double k[9]) override;
  // a spring of stiffness k from add_stiffness (a plugin without tangent):
  // k on the diagonal, k off it
  void add_spring_bound(Index i, double k) { row_sum_[i] += 2.0 * k; }
  const std::vector<double>& row_sum() const { return row_sum_; }

 private:
  std::vector<double> row_sum_;
};

// Solves K du = rhs for the free degrees of freedom. Keeps the symbolic
// analysis while the sparsity pattern stays the same (the bonds do; contacts
// may add pairs).
class TangentSolver {
 public:
  TangentSolver();
  ~TangentSolver();
  // Factorises the assembled matrix (plus a small diagonal shift that makes
  // mechanisms, e.g. the lateral motion of a straight unloaded chain,
  // solvable) and solves. Returns false if the factorisation failed.
  // `shift` adds shift * |K_dd| to each diagonal entry (Levenberg-Marquardt).
  bool solve(const TangentAssembler& assembled, std::span<const double> rhs, std::span<double> solution,
             double shift = 0.0);
  std::uint64_t factorizations() const { return factorizations_; }
  std::uint64_t analyses() const { return analyses_; }
  double seconds() const { return seconds_; }
  // negative pivots of the last factorisation (below -1e-10 of the largest
  // in size): the number of negative eigenvalues of the shifted tangent
  // (Sylvester's law of inertia)
  std::size_t negative_pivots() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint64_t factorizations_ = 0, analyses_ = 0;
  double seconds_ = 0;
};

}  // namespace myodem
