#pragma once
// The F-operator of areal surface texture (ISO 25178-2 §3.1.4): the nominal form a height
// map is measured against, fitted by least squares to its valid (finite) pixels and
// subtracted, so that what remains is the surface's texture or relief on it.
#include <string_view>

#include "semfield/core/enum_names.h"
#include "semfield/core/image.h"

namespace semfield {

enum class FormRemoval {
  kNone,
  kPlane,      // a + b·x + c·y: the specimen's tilt on the stage
  kQuadratic,  // the plane and x², xy, y²: a bowed print or a curved grain's dome
};
template <>
struct EnumNames<FormRemoval> {
  static constexpr std::string_view kWhat = "form removal";
  static constexpr EnumName<FormRemoval> kNames[] = {{FormRemoval::kNone, "none"},
                                                     {FormRemoval::kPlane, "plane"},
                                                     {FormRemoval::kQuadratic, "quadratic"}};
};

// Subtracts the form fitted to the finite pixels of `height` (NaN pixels stay NaN) on a grid
// of `pixel_x` × `pixel_y` (any unit; the result does not depend on it, the conditioning
// does). InputError when fewer valid pixels than the form has coefficients, or when they
// do not determine it (all on one line).
void RemoveForm(FloatImage& height, FormRemoval form, double pixel_x = 1, double pixel_y = 1);

}  // namespace semfield
