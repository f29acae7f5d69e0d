#pragma once
//! Shared array types. Batches are row-major (N, k) so NumPy arrays map without copies.

#include <Eigen/Core>

namespace psdtrace {

template <typename Scalar, int Cols>
using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Cols, Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor>;

using RowMatrixX2d = RowMatrix<double, 2>;
using RowMatrixX4d = RowMatrix<double, 4>;
using RowMatrixX4f = RowMatrix<float, 4>;
using RowMatrixX4s = RowMatrix<std::int16_t, 4>;
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace psdtrace
