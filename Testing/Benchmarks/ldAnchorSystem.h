// SPDX-License-Identifier: BSD-3-Clause
// The linear system of a steady solve (ld::Solver::SolveSteady), assembled for other solvers:
// the anchors of ldAnchorBenchmark (hypre, PyAMG) solve exactly these rows.
//
// A is the 7-point operator (A x)_i = sum_faces D_f (x_i - x_nb) / h^2 + (wall terms) D_i x_i
// + Ka_i x_i in the caller's units (no scaling: a relative residual does not see one), b the
// source rates. Rows that the steady solver holds at 0 (no coupling and no absorption, or
// infinite Ka) become identity rows with b = 0 and no coupling, so that A stays symmetric
// positive definite; the solver's answer is 0 there, which such a row reproduces.
#ifndef ldAnchorSystem_h
#define ldAnchorSystem_h

#include "ldProblem.h"

#include <string>
#include <vector>

namespace anchor
{

/// A symmetric 7-point matrix on the grid of a problem: the diagonal and the couplings to the
/// +x, +y, +z neighbours (a_{i,i+1}, a_{i,i+nx}, a_{i,i+nx*ny}; 0 where there is none), and b.
struct System
{
  int Dims[3] = { 1, 1, 1 };
  std::vector<double> Diag, Xp, Yp, Zp, B;
  /// 1 for the identity rows (points the solver holds at 0).
  std::vector<char> Held;
  std::size_t Size() const { return this->Diag.size(); }
};

/// The rows SolveSteady solves for `p` (see the file's comment).
System Assemble(const ld::Problem& p);

/// y = A x.
void Multiply(const System& s, const std::vector<double>& x, std::vector<double>& y);

/// ||b - A x||_2 / ||b||_2: the one norm every solver's answer is judged by.
double RelativeResidual(const System& s, const std::vector<double>& x);

/**
 * b - A x computed by the project's own code, not from the System: one FTCS step of the C++
 * reference backend from x gives x' - x = dt (b - A x)_i / (1 + dt Ka_i) (ld::Solver's step),
 * so that the exported matrix can be checked against the operator the solvers use. x >= 0:
 * the step clamps at 0 (where x >= 0 and dt is the stability limit it never has to). 0 on the
 * held rows (where the step is not defined for infinite Ka).
 */
bool OperatorResidual(const ld::Problem& p, const std::vector<double>& x, std::vector<double>& r,
  std::string& error);

/// A lower bound on the smallest eigenvalue of A (Gershgorin: A is diagonally dominant with a
/// non-positive off-diagonal), over the rows that are not held; 0 when none is strictly dominant.
double SmallestEigenvalueBound(const System& s);

double Norm(const std::vector<double>& v);

/// Writes the raw float64 arrays (little endian, x fastest) of `s` into `dir` as diag.f64,
/// xp.f64, yp.f64, zp.f64, b.f64; false on an I/O error.
bool WriteSystem(const System& s, const std::string& dir);
bool WriteVector(const std::vector<double>& v, const std::string& path);

} // namespace anchor

#endif
