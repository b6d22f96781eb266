#pragma once
// A signed-distance field as its users call it: n points in, n values out.
#include <cstddef>
#include <functional>

namespace semfield {

// Evaluates the SDF at n points (xyz interleaved) into sdf (n floats), in whatever frame the
// caller and the field share (training coordinates for a trained field).
using SdfFunction = std::function<void(const float* points, std::size_t n, float* sdf)>;

}  // namespace semfield
