// The least-squares kernel design (KernelDesign::kLeastSquares, docs/calibration.md 9): a weighted
// least-squares FIR fit of 1/alpha on a dense frequency grid, solved as a symmetric Toeplitz system
// by Levinson's recursion. Beyond the paper, whose kernel is the windowed inverse FFT of 1/alpha
// (Sect. 6.4.2, KernelDesign.cpp).
#pragma once

#include <complex>
#include <functional>
#include <vector>

#include "calibration/CalibrationParams.hpp"

namespace staff::calibration {

// Solves T x = b for every right-hand side in `rhs` (in place), T the symmetric Toeplitz matrix
// with first column `column` (T_jl = column[|j - l|]), by Levinson's recursion (Golub and Van
// Loan, Algorithm 4.7.2): O(n^2) per right-hand side, the Yule-Walker part shared. T must be
// positive definite; returns false (rhs unspecified) when the recursion finds it is not.
bool solveSymmetricToeplitz(const std::vector<double>& column,
                            std::vector<std::vector<double>>& rhs);

// The kernels g^(c) (length Nkern, one per kept position c = firstKept() + i, i < Nshift) whose
// response G(f) = sum_j g_j e^{2 pi i f (j - c) / fs} fits 1/alpha as params.leastSquares says
// (CalibrationParams.hpp). alpha(f) gives the component's transfer function (V/nT) at f >= 0.
// The transition band's weight is raised tenfold (up to four times) while |G alpha| exceeds 1
// there; throws core::ConfigError naming `prefix`.least_squares when the design still fails
// (no positive definite system, or |G| above |1/alpha| in the transition band).
std::vector<std::vector<double>> designLeastSquaresKernels(
    const CalibrationParams& params, double sampleRateHz,
    const std::function<std::complex<double>(double)>& alpha,
    const std::string& prefix = "calibration");

}  // namespace staff::calibration
