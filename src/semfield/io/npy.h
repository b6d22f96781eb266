#pragma once
// The .npy format (NumPy format versions 1–3), parsed and written by the project.
// Reading accepts little-endian float32/float64 (and uint8, int32, int64, bool for
// completeness) in C or Fortran order; conversions to matrices honour the order.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/image.h"

namespace semfield {

enum class NpyType { kFloat32, kFloat64, kUInt8, kInt32, kInt64, kBool };

struct NpyArray {
  NpyType type = NpyType::kFloat64;
  bool fortran_order = false;
  std::vector<std::int64_t> shape;
  std::vector<std::byte> data;  // raw little-endian elements

  std::int64_t ElementCount() const;
  std::string ShapeString() const;  // "(3, 4)"
};

// An array's header: everything but the data, which follows in `data_bytes` bytes from
// byte `header_bytes` of the file.
struct NpyHeader {
  NpyType type = NpyType::kFloat64;
  bool fortran_order = false;
  std::vector<std::int64_t> shape;
  std::size_t header_bytes = 0;
  std::size_t data_bytes = 0;
};
// From the file's first bytes (any prefix that holds the header; 64 KiB always do, since a
// longer header is refused); the errors are ParseNpy's.
NpyHeader ParseNpyHeader(std::span<const std::byte> prefix, const std::string& what);
inline constexpr std::size_t kMostNpyHeaderBytes = 65536;

// Throws InputError("<what>: ...") on a bad magic, header, dtype or a data size that does
// not match the shape. `what` names the array in messages (e.g. "camera/001.npz:depth_map").
NpyArray ParseNpy(std::span<const std::byte> bytes, const std::string& what);
std::vector<std::byte> SerializeNpy(const NpyArray& array);

// Conversions with shape checks; the InputError names `what`, the expected and the actual
// shape and dtype. Float arrays only (float32 or float64).
Eigen::MatrixXd ToMatrix(const NpyArray& array, const std::string& what, int rows, int cols);
FloatImage ToFloatImage(const NpyArray& array, const std::string& what);

NpyArray FromMatrix(const Eigen::MatrixXd& m);     // float64, C order
NpyArray FromFloatImage(const FloatImage& image);  // float32, C order

}  // namespace semfield
