#include "semfield/baseline/frankot_chellappa.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <opencv2/core.hpp>

namespace semfield {
namespace {

// Angular frequency of DFT bin k of n, radians per sample, in [−π, π).
double Frequency(int k, int n) { return 2 * std::numbers::pi * (k < (n + 1) / 2 ? k : k - n) / n; }

}  // namespace

FloatImage FrankotChellappa(const FloatImage& dh_dcol, const FloatImage& dh_drow) {
  const int H = static_cast<int>(dh_dcol.rows()), W = static_cast<int>(dh_dcol.cols());
  if (dh_drow.rows() != H || dh_drow.cols() != W)
    throw std::logic_error("FrankotChellappa: the gradient images differ in size");
  if (H < 2 || W < 2) throw std::logic_error("FrankotChellappa: needs at least 2 × 2 pixels");
  if (!dh_dcol.allFinite() || !dh_drow.allFinite())
    throw std::logic_error("FrankotChellappa: non-finite gradient");

  // Even extension of h about the image borders: h(2W − 1 − c) = h(c), so ∂h/∂col changes
  // sign in the mirrored columns and ∂h/∂row in the mirrored rows.
  const int R = 2 * H, C = 2 * W;
  cv::Mat p(R, C, CV_64F), q(R, C, CV_64F);
  for (int r = 0; r < R; ++r) {
    const bool flip_r = r >= H;
    const int sr = flip_r ? R - 1 - r : r;
    for (int c = 0; c < C; ++c) {
      const bool flip_c = c >= W;
      const int sc = flip_c ? C - 1 - c : c;
      p.at<double>(r, c) = (flip_c ? -1.0 : 1.0) * dh_dcol(sr, sc);
      q.at<double>(r, c) = (flip_r ? -1.0 : 1.0) * dh_drow(sr, sc);
    }
  }
  cv::Mat P, Q;
  cv::dft(p, P, cv::DFT_COMPLEX_OUTPUT);
  cv::dft(q, Q, cv::DFT_COMPLEX_OUTPUT);
  // With h = Σ Ĥ·e^{i(ωc·c + ωr·r)}: minimising |iωc·Ĥ − P|² + |iωr·Ĥ − Q|² gives
  // Ĥ = −i(ωc·P + ωr·Q) / (ωc² + ωr²). The mean (ω = 0) is left at 0, and so are the
  // Nyquist bins, whose derivative a sampled field cannot represent with a sign.
  cv::Mat Hf(R, C, CV_64FC2);
  for (int r = 0; r < R; ++r) {
    const double wr = Frequency(r, R);
    for (int c = 0; c < C; ++c) {
      const double wc = Frequency(c, C);
      if ((r == 0 && c == 0) || 2 * r == R || 2 * c == C) {
        Hf.at<cv::Vec2d>(r, c) = {0.0, 0.0};
        continue;
      }
      const cv::Vec2d a = P.at<cv::Vec2d>(r, c), b = Q.at<cv::Vec2d>(r, c);
      const double d = wc * wc + wr * wr;
      // −i·(x + iy) = y − ix
      const double re = wc * a[0] + wr * b[0], im = wc * a[1] + wr * b[1];
      Hf.at<cv::Vec2d>(r, c) = {im / d, -re / d};
    }
  }
  cv::Mat h;
  cv::idft(Hf, h, cv::DFT_SCALE | cv::DFT_COMPLEX_OUTPUT);
  FloatImage out(H, W);
  double mean = 0;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) mean += h.at<cv::Vec2d>(r, c)[0];
  mean /= static_cast<double>(H) * W;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) out(r, c) = static_cast<float>(h.at<cv::Vec2d>(r, c)[0] - mean);
  return out;
}

}  // namespace semfield
