#include "semfield/core/form_removal.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "semfield/core/error.h"

namespace semfield {
namespace {

// h = form + texture on a 40 × 30 grid of 0.5 × 0.25 units; the texture is orthogonal to no
// form in particular, so only the form's removal is checked exactly: a texture-free field.
FloatImage Field(double a, double bx, double by, double cxx, double cxy, double cyy) {
  FloatImage h(30, 40);
  for (int r = 0; r < 30; ++r)
    for (int c = 0; c < 40; ++c) {
      const double x = 0.5 * c, y = -0.25 * r;
      h(r, c) = static_cast<float>(a + bx * x + by * y + cxx * x * x + cxy * x * y + cyy * y * y);
    }
  return h;
}

TEST(FormRemoval, APlaneAndASecondOrderFormAreRemovedWhole) {
  FloatImage plane = Field(2, 0.3, -0.7, 0, 0, 0);
  plane(3, 4) = std::numeric_limits<float>::quiet_NaN();
  RemoveForm(plane, FormRemoval::kPlane, 0.5, 0.25);
  EXPECT_TRUE(std::isnan(plane(3, 4)));
  plane(3, 4) = 0;
  EXPECT_LT(plane.cwiseAbs().maxCoeff(), 1e-4);

  FloatImage bowl = Field(-1, 0.1, 0.2, 0.02, -0.01, 0.05);
  FloatImage kept = bowl;
  RemoveForm(kept, FormRemoval::kPlane, 0.5, 0.25);
  EXPECT_GT(kept.cwiseAbs().maxCoeff(), 0.1);  // a plane does not take a bowl away
  RemoveForm(bowl, FormRemoval::kQuadratic, 0.5, 0.25);
  EXPECT_LT(bowl.cwiseAbs().maxCoeff(), 1e-4);

  FloatImage untouched = Field(1, 1, 1, 0, 0, 0);
  RemoveForm(untouched, FormRemoval::kNone);
  EXPECT_EQ(untouched, Field(1, 1, 1, 0, 0, 0));
}

TEST(FormRemoval, TooFewOrCollinearHeightsDoNotDetermineAForm) {
  FloatImage h = FloatImage::Constant(5, 5, std::numeric_limits<float>::quiet_NaN());
  h(0, 0) = 1, h(1, 1) = 2;
  EXPECT_THROW(RemoveForm(h, FormRemoval::kPlane), InputError);
  h(2, 2) = 3, h(3, 3) = 4;  // four on a line
  EXPECT_THROW(RemoveForm(h, FormRemoval::kPlane), InputError);
  h(0, 4) = 0;
  RemoveForm(h, FormRemoval::kPlane);
}

}  // namespace
}  // namespace semfield
