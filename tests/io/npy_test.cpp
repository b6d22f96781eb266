#include "semfield/io/npy.h"

#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/npz.h"
#include "support/memory_limit.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

const std::filesystem::path kData = SEMFIELD_TEST_DATA_DIR;

std::vector<std::byte> Bytes(const std::string& s) {
  std::vector<std::byte> b(s.size());
  std::memcpy(b.data(), s.data(), s.size());
  return b;
}

// An npy file as NumPy 1.x would write it, with `header` as the dict and `payload` after.
std::vector<std::byte> HandMadeNpy(std::string header, const std::string& payload) {
  header.push_back('\n');
  std::string file = std::string("\x93NUMPY\x01\x00", 8);
  file.push_back(static_cast<char>(header.size() & 0xff));
  file.push_back(static_cast<char>(header.size() >> 8));
  return Bytes(file + header + payload);
}

TEST(Npy, RoundTripKeepsTypeShapeAndBytes) {
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, std::nan("");
  const NpyArray a = FromMatrix(m);
  const std::vector<std::byte> bytes = SerializeNpy(a);
  EXPECT_EQ((bytes.size() - a.data.size()) % 64, 0u);  // data 64-byte aligned, like NumPy
  const NpyArray b = ParseNpy(bytes, "m");
  EXPECT_EQ(b.type, NpyType::kFloat64);
  EXPECT_EQ(b.shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(b.data, a.data);
  const Eigen::MatrixXd back = ToMatrix(b, "m", 2, 3);
  EXPECT_EQ(back(1, 1), 5);
  EXPECT_TRUE(std::isnan(back(1, 2)));
}

TEST(Npy, FortranOrderIsHonoured) {
  const float values[] = {1, 2, 3, 4, 5, 6};  // column-major 2×3: [[1,3,5],[2,4,6]]
  const NpyArray a =
      ParseNpy(HandMadeNpy("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }",
                           std::string(reinterpret_cast<const char*>(values), sizeof(values))),
               "a");
  const FloatImage image = ToFloatImage(a, "a");
  EXPECT_EQ(image(0, 1), 3);
  EXPECT_EQ(image(1, 2), 6);
  EXPECT_EQ(ToMatrix(a, "a", 2, 3)(1, 0), 2);
}

TEST(Npy, ReadsFilesWrittenByNumpy) {
  for (const char* name : {"camera_c_order.npz", "camera_fortran.npz"}) {
    SCOPED_TRACE(name);
    const NpzArchive archive = ReadNpz(kData / "numpy" / name);
    const Eigen::MatrixXd K = ToMatrix(archive.at("intrinsic_mat"), "K", 3, 3);
    EXPECT_EQ(K(0, 0), 4000.0);
    EXPECT_EQ(K(1, 2), 6.0);
    const Eigen::MatrixXd Rt = ToMatrix(archive.at("extrinsic_mat"), "Rt", 3, 4);
    EXPECT_EQ(Rt(1, 3), -0.2);
    EXPECT_EQ(Rt(2, 3), 30.0);
    const FloatImage depth = ToFloatImage(archive.at("depth_map"), "depth");
    ASSERT_EQ(depth.rows(), 12);
    ASSERT_EQ(depth.cols(), 16);
    EXPECT_TRUE(std::isnan(depth(0, 2)));
    EXPECT_FLOAT_EQ(depth(5, 7), static_cast<float>((5 * 16 + 7) / 7.0f + 25));
    EXPECT_FLOAT_EQ(ToFloatImage(archive.at("conf_map"), "conf")(11, 15), 1.0f);
  }
}

TEST(Npy, RejectsMalformedArrays) {
  const std::string payload(8 * 6, '\0');
  auto parse = [](const std::vector<std::byte>& b) { return ParseNpy(b, "x.npz:arr"); };
  EXPECT_THROW(parse(Bytes("not an npy file at all")), InputError);
  EXPECT_THROW(
      parse(HandMadeNpy("{'descr': '>f8', 'fortran_order': False, 'shape': (2, 3), }", payload)),
      InputError);  // big-endian
  EXPECT_THROW(
      parse(HandMadeNpy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 4), }", payload)),
      InputError);  // data shorter than the shape
  EXPECT_THROW(
      parse(HandMadeNpy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3)", payload)),
      InputError);  // unterminated dict
  EXPECT_THROW(
      parse(HandMadeNpy("{'descr': '<f8', 'fortran_order': Maybe, 'shape': (2, 3), }", payload)),
      InputError);
  EXPECT_THROW(parse(HandMadeNpy("{'descr': '<f8', 'shape': (2, 3), }", payload)), InputError);
  // Found by the fuzzer: elements without a comma once parsed as a zero-size shape.
  EXPECT_THROW(
      parse(HandMadeNpy("{'descr': '<f4', 'fortran_order': False, 'shape': (732 0), }", "")),
      InputError);
  try {
    ToMatrix(
        parse(HandMadeNpy("{'descr': '<f8', 'fortran_order': False, 'shape': (6,), }", payload)),
        "cam.npz:intrinsic_mat", 3, 3);
    FAIL() << "a 1-D array was accepted as a matrix";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam.npz:intrinsic_mat"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("(6,)"), std::string::npos);
  }
  const NpyArray ints =
      parse(HandMadeNpy("{'descr': '<i8', 'fortran_order': False, 'shape': (2, 3), }", payload));
  EXPECT_THROW(ToMatrix(ints, "ints", 2, 3), InputError);  // wrong dtype for a matrix
}

// An array named as stored is written as it is: the archive holds its bytes in full, and
// reads back the same as a deflated one.
TEST(Npz, StoredArraysAreWrittenUncompressed) {
  testing::TempDir dir;
  NpzArchive archive;
  archive["zeros"] = FromFloatImage(FloatImage::Zero(100, 100));
  WriteNpz(dir / "deflated.npz", archive);
  WriteNpz(dir / "stored.npz", archive, {"zeros"});
  EXPECT_LT(std::filesystem::file_size(dir / "deflated.npz"), 5000u);
  EXPECT_GT(std::filesystem::file_size(dir / "stored.npz"), 40000u);
  EXPECT_EQ(ReadNpz(dir / "stored.npz").at("zeros").data, archive.at("zeros").data);
  EXPECT_EQ(ReadNpz(dir / "deflated.npz").at("zeros").data, archive.at("zeros").data);
}

TEST(Npz, RoundTripAndTruncation) {
  testing::TempDir dir;
  NpzArchive archive;
  FloatImage image(30, 40);
  image.setRandom();
  archive["depth_map"] = FromFloatImage(image);
  archive["intrinsic_mat"] = FromMatrix(Eigen::Matrix3d::Identity());
  WriteNpz(dir / "a.npz", archive);
  const NpzArchive back = ReadNpz(dir / "a.npz");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back.at("depth_map").data, archive.at("depth_map").data);
  EXPECT_THROW(RequireArray(back, "conf_map", dir / "a.npz"), InputError);

  std::vector<std::byte> bytes = ReadFileBytes(dir / "a.npz");
  bytes.resize(bytes.size() / 2);
  WriteFileAtomically(dir / "truncated.npz", bytes);
  try {
    ReadNpz(dir / "truncated.npz");
    FAIL() << "a truncated npz was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated.npz"), std::string::npos) << e.what();
  }
  // A flipped byte in the compressed data fails the CRC check.
  std::vector<std::byte> corrupt = ReadFileBytes(dir / "a.npz");
  corrupt[200] ^= std::byte{0x5a};
  WriteFileAtomically(dir / "corrupt.npz", corrupt);
  EXPECT_THROW(ReadNpz(dir / "corrupt.npz"), InputError);
  EXPECT_THROW(ReadNpz(dir / "missing.npz"), InputError);
  // An entry whose array header declares more data than the entry holds is corrupt, found
  // from the header alone (it used to inflate the declared size first).
  NpzArchive forged;
  forged["depth_map"] = FromFloatImage(FloatImage::Zero(4, 4));
  forged["depth_map"].shape = {16000, 16000};
  WriteNpz(dir / "forged.npz", forged);
  try {
    ReadNpz(dir / "forged.npz");
    FAIL() << "a forged shape was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("but its array needs 1024000128"), std::string::npos)
        << e.what();
  }
  // A zero-byte file says so (it used to read as an archive without arrays).
  WriteFileAtomically(dir / "empty.npz", {});
  try {
    ReadNpz(dir / "empty.npz");
    FAIL() << "a zero-byte npz was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.npz: empty file (0 bytes)"), std::string::npos)
        << e.what();
  }
}

// An archive whose arrays do not fit in the memory left is refused before they are inflated
// (a 30 KB file of 16 MB of zeros, under an 8 MB limit).
TEST(Npz, ArraysBeyondTheMemoryAvailableAreRefused) {
  testing::TempDir dir;
  NpzArchive archive;
  archive["depth_map"] = FromFloatImage(FloatImage::Zero(2000, 2000));
  WriteNpz(dir / "zeros.npz", archive);
  ASSERT_LT(std::filesystem::file_size(dir / "zeros.npz"), 100000u);
  EXPECT_EQ(ReadNpz(dir / "zeros.npz").at("depth_map").data.size(), 16000000u);
  testing::MemoryLimit limit("8M");
  try {
    ReadNpz(dir / "zeros.npz");
    FAIL() << "16 MB of arrays were read under an 8 MB limit";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("zeros.npz: its arrays declare 0.01 GiB, more than the"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace semfield
