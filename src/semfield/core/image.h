#pragma once
// Per-pixel maps as row-major Eigen matrices: (row, col) = (y, x), so data() is in the
// same order as an image file or an npy array of shape (H, W).
#include <cstdint>

#include <Eigen/Core>

namespace semfield {

using FloatImage = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ByteImage = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace semfield
