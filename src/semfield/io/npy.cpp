#include "semfield/io/npy.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <limits>
#include <string_view>

#include "semfield/core/error.h"

namespace semfield {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;

struct TypeInfo {
  NpyType type;
  const char* descr;
  size_t size;
};
constexpr TypeInfo kTypes[] = {
    {NpyType::kFloat32, "<f4", 4}, {NpyType::kFloat64, "<f8", 8}, {NpyType::kUInt8, "|u1", 1},
    {NpyType::kInt32, "<i4", 4},   {NpyType::kInt64, "<i8", 8},   {NpyType::kBool, "|b1", 1},
};

const TypeInfo& Info(NpyType type) {
  for (const TypeInfo& info : kTypes)
    if (info.type == type) return info;
  throw std::logic_error("unknown NpyType");
}

[[noreturn]] void Fail(const std::string& what, const std::string& problem) {
  throw InputError(what + ": " + problem);
}

// The header is a Python dict literal such as
// {'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }
// Only the three keys NumPy writes are accepted.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& what) : text_(text), what_(what) {}

  void Parse(NpyArray& array) {
    bool have_descr = false, have_order = false, have_shape = false;
    Expect('{');
    while (true) {
      SkipSpace();
      if (Peek() == '}') break;
      const std::string key = QuotedString();
      Expect(':');
      if (key == "descr") {
        const std::string descr = QuotedString();
        array.type = TypeFromDescr(descr);
        have_descr = true;
      } else if (key == "fortran_order") {
        array.fortran_order = Boolean();
        have_order = true;
      } else if (key == "shape") {
        array.shape = Shape();
        have_shape = true;
      } else {
        Fail(what_, "npy header has unknown key '" + key + "'");
      }
      SkipSpace();
      if (Peek() == ',') ++pos_;
    }
    if (!have_descr || !have_order || !have_shape)
      Fail(what_, "npy header lacks one of 'descr', 'fortran_order', 'shape'");
  }

 private:
  char Peek() {
    if (pos_ >= text_.size()) Fail(what_, "npy header ends early");
    return text_[pos_];
  }
  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  void Expect(char c) {
    SkipSpace();
    if (Peek() != c) Fail(what_, std::string("malformed npy header: expected '") + c + "'");
    ++pos_;
  }
  std::string QuotedString() {
    SkipSpace();
    const char quote = Peek();
    if (quote != '\'' && quote != '"') Fail(what_, "malformed npy header: expected a string");
    const size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string_view::npos) Fail(what_, "malformed npy header: unterminated string");
    std::string s(text_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return s;
  }
  bool Boolean() {
    SkipSpace();
    if (text_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (text_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    Fail(what_, "malformed npy header: fortran_order is not True or False");
  }
  std::vector<std::int64_t> Shape() {
    Expect('(');
    std::vector<std::int64_t> shape;
    while (true) {
      SkipSpace();
      if (Peek() == ')') {
        ++pos_;
        return shape;
      }
      if (!std::isdigit(static_cast<unsigned char>(Peek())))
        Fail(what_, "malformed npy header: shape is not a tuple of non-negative integers");
      std::int64_t value = 0;
      while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_]))) {
        if (value > (std::numeric_limits<std::int64_t>::max() - 9) / 10)
          Fail(what_, "npy shape overflows");
        value = value * 10 + (text_[pos_++] - '0');
      }
      shape.push_back(value);
      SkipSpace();
      if (Peek() == ',') {
        ++pos_;
      } else if (Peek() != ')') {
        Fail(what_, "malformed npy header: shape elements must be separated by commas");
      }
    }
  }
  NpyType TypeFromDescr(const std::string& descr) {
    for (const TypeInfo& info : kTypes)
      if (descr == info.descr) return info.type;
    // NumPy writes '|u1' but '<u1' and '=f8'-style names are equivalent on little-endian.
    if (descr == "<u1") return NpyType::kUInt8;
    if (descr == "<b1") return NpyType::kBool;
    Fail(what_, "unsupported npy dtype '" + descr +
                    "' (supported: <f4, <f8, |u1, <i4, <i8, |b1; big-endian is not)");
  }

  std::string_view text_;
  const std::string& what_;
  size_t pos_ = 0;
};

std::uint32_t ReadLittleEndian(const std::byte* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | std::to_integer<std::uint32_t>(p[i]);
  return v;
}

template <typename T>
T ElementAt(const NpyArray& a, std::int64_t i) {
  T v;
  std::memcpy(&v, a.data.data() + i * sizeof(T), sizeof(T));
  return v;
}

double FloatElement(const NpyArray& a, std::int64_t i) {
  return a.type == NpyType::kFloat32 ? ElementAt<float>(a, i) : ElementAt<double>(a, i);
}

void RequireFloat2D(const NpyArray& a, const std::string& what) {
  if (a.type != NpyType::kFloat32 && a.type != NpyType::kFloat64)
    Fail(what, std::string("dtype is ") + Info(a.type).descr + ", expected <f4 or <f8");
  if (a.shape.size() != 2) Fail(what, "has shape " + a.ShapeString() + ", expected a 2-D array");
}

}  // namespace

std::int64_t NpyArray::ElementCount() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::string NpyArray::ShapeString() const {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

NpyHeader ParseNpyHeader(std::span<const std::byte> prefix, const std::string& what) {
  if (prefix.size() < kMagicSize + 4 || std::memcmp(prefix.data(), kMagic, kMagicSize) != 0)
    Fail(what, "not an npy array (bad magic)");
  const int major = std::to_integer<int>(prefix[6]);
  if (major < 1 || major > 3) Fail(what, "unsupported npy format version " + std::to_string(major));
  const int length_bytes = major == 1 ? 2 : 4;
  const size_t header_start = 8 + length_bytes;
  if (prefix.size() < header_start) Fail(what, "npy header truncated");
  const size_t header_length = ReadLittleEndian(prefix.data() + 8, length_bytes);
  if (header_start + header_length > kMostNpyHeaderBytes)
    Fail(what, "npy header of " + std::to_string(header_length) + " bytes is implausibly long");
  if (prefix.size() < header_start + header_length) Fail(what, "npy header truncated");
  const std::string_view text(reinterpret_cast<const char*>(prefix.data() + header_start),
                              header_length);
  NpyArray array;
  HeaderParser(text, what).Parse(array);
  constexpr std::int64_t kMaxElements = std::int64_t{1} << 34;  // 16 G: beyond any image stack
  std::int64_t count = 1;
  for (std::int64_t d : array.shape) {
    if (d > 0 && count > kMaxElements / d)
      Fail(what, "npy shape " + array.ShapeString() + " is too large");
    count *= d;
  }
  return {array.type, array.fortran_order, std::move(array.shape), header_start + header_length,
          static_cast<size_t>(count) * Info(array.type).size};
}

NpyArray ParseNpy(std::span<const std::byte> bytes, const std::string& what) {
  NpyHeader header = ParseNpyHeader(bytes.first(std::min(bytes.size(), kMostNpyHeaderBytes)), what);
  NpyArray array{header.type, header.fortran_order, std::move(header.shape), {}};
  if (bytes.size() - header.header_bytes != header.data_bytes) {
    Fail(what, "npy data holds " + std::to_string(bytes.size() - header.header_bytes) +
                   " bytes, shape " + array.ShapeString() + " of " + Info(array.type).descr +
                   " needs " + std::to_string(header.data_bytes) + " (truncated or corrupt)");
  }
  array.data.assign(bytes.begin() + header.header_bytes, bytes.end());
  return array;
}

std::vector<std::byte> SerializeNpy(const NpyArray& array) {
  std::string header = std::string("{'descr': '") + Info(array.type).descr +
                       "', 'fortran_order': " + (array.fortran_order ? "True" : "False") +
                       ", 'shape': " + array.ShapeString() + ", }";
  // NumPy pads the header with spaces and a newline so the data starts 64-byte aligned.
  const size_t unpadded = kMagicSize + 2 + 2 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::vector<std::byte> out(kMagicSize + 4 + header.size() + array.data.size());
  std::memcpy(out.data(), kMagic, kMagicSize);
  out[6] = std::byte{1};
  out[7] = std::byte{0};
  out[8] = static_cast<std::byte>(header.size() & 0xff);
  out[9] = static_cast<std::byte>(header.size() >> 8);
  std::memcpy(out.data() + 10, header.data(), header.size());
  if (!array.data.empty())
    std::memcpy(out.data() + 10 + header.size(), array.data.data(), array.data.size());
  return out;
}

Eigen::MatrixXd ToMatrix(const NpyArray& a, const std::string& what, int rows, int cols) {
  RequireFloat2D(a, what);
  if (a.shape[0] != rows || a.shape[1] != cols) {
    Fail(what, "has shape " + a.ShapeString() + ", expected (" + std::to_string(rows) + ", " +
                   std::to_string(cols) + ")");
  }
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      m(r, c) = FloatElement(a, a.fortran_order ? c * rows + r : r * cols + c);
  return m;
}

FloatImage ToFloatImage(const NpyArray& a, const std::string& what) {
  RequireFloat2D(a, what);
  const Eigen::Index rows = a.shape[0], cols = a.shape[1];
  FloatImage image(rows, cols);
  if (a.type == NpyType::kFloat32 && !a.fortran_order) {
    if (image.size() > 0) std::memcpy(image.data(), a.data.data(), a.data.size());
    return image;
  }
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c)
      image(r, c) =
          static_cast<float>(FloatElement(a, a.fortran_order ? c * rows + r : r * cols + c));
  return image;
}

NpyArray FromMatrix(const Eigen::MatrixXd& m) {
  NpyArray a;
  a.type = NpyType::kFloat64;
  a.shape = {m.rows(), m.cols()};
  a.data.resize(sizeof(double) * m.size());
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = m;
  std::memcpy(a.data.data(), row_major.data(), a.data.size());
  return a;
}

NpyArray FromFloatImage(const FloatImage& image) {
  NpyArray a;
  a.type = NpyType::kFloat32;
  a.shape = {image.rows(), image.cols()};
  a.data.resize(sizeof(float) * image.size());
  if (image.size()) std::memcpy(a.data.data(), image.data(), a.data.size());
  return a;
}

}  // namespace semfield
