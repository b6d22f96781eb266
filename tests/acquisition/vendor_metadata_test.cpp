#include "semfield/acquisition/vendor_metadata.h"

#include <string>

#include <gtest/gtest.h>

#include "semfield/core/text.h"

#include "semfield/core/error.h"

namespace semfield {
namespace {

// A SmartSEM tag as the microscope writes it: unlabelled numbers, then KEY / "Label = value"
// pairs, CRLF, Latin-1 µ (0xB5) and ° (0xB0); the reference AP_PIXEL_SIZE differs from the
// stored pixel.
const std::string kZeiss =
    "0\r\n0\r\n1\r\n2\r\nAP_PIXEL_SIZE\r\nPixel Size = 111.6 nm\r\nAP_IMAGE_PIXEL_SIZE\r\n"
    "Image Pixel Size = 55.82 nm\r\nAP_STAGE_AT_T\r\nStage at T = -9.0 \xb0\r\nAP_STAGE_AT_R\r\n"
    "Stage at R = 90.5 \xb0\r\nAP_WD\r\nWD = 8.5 mm\r\nAP_ACTUALKV\r\nEHT = 5.00 kV\r\nAP_MAG\r\n"
    "Mag = 1.00 K X\r\nDP_DETECTOR_CHANNEL\r\nSignal A = 4QBSD\r\nDP_4QBSD_Q1\r\nQ1 = Off\r\n"
    "DP_4QBSD_Q2\r\nQ2 = Off\r\nDP_4QBSD_Q3\r\nQ3 = On\r\nDP_4QBSD_Q4\r\nQ4 = Off\r\n"
    "DP_IMAGE_STORE\r\nStore resolution = 2048 * 1536\r\nAP_SCANROTATION\r\n"
    "Scan Rotation = 0.0 \xb0\r\nDP_TILT_CORRECTION\r\nTilt Corrn. = Off\r\nAP_DATE\r\n"
    "Date :17 Dec 2026\r\nAP_TIME\r\nTime :10:11:12\r\nEND\r\n";

TEST(VendorMetadata, ZeissFieldsByKey) {
  const AcquisitionMetadata m = ParseZeissMetadata(kZeiss, "a.tif");
  EXPECT_DOUBLE_EQ(*m.pixel_size_um, 0.05582);  // the stored pixel, not AP_PIXEL_SIZE
  EXPECT_DOUBLE_EQ(*m.tilt_deg, -9.0);
  EXPECT_DOUBLE_EQ(*m.rotation_deg, 90.5);
  EXPECT_DOUBLE_EQ(*m.working_distance_mm, 8.5);
  EXPECT_DOUBLE_EQ(*m.voltage_kv, 5.0);
  EXPECT_DOUBLE_EQ(*m.magnification, 1000);
  EXPECT_EQ(*m.image_width, 2048);
  EXPECT_EQ(*m.image_height, 1536);
  EXPECT_FALSE(*m.tilt_correction);
  ASSERT_TRUE(m.channel);
  EXPECT_EQ(m.channel->Name(), "Q3");
  EXPECT_EQ(m.acquired, "17 Dec 2026 10:11:12");

  // UTF-8 µ and °, LF line ends, an SE detector.
  std::string utf8 =
      "AP_IMAGE_PIXEL_SIZE\nImage Pixel Size = 0.25 \xc2\xb5m\nAP_STAGE_AT_T\nStage at T = 12 "
      "\xc2\xb0\nDP_DETECTOR_CHANNEL\nSignal A = SE2\n";
  const AcquisitionMetadata u = ParseZeissMetadata(utf8, "b.tif");
  EXPECT_DOUBLE_EQ(*u.pixel_size_um, 0.25);
  EXPECT_DOUBLE_EQ(*u.tilt_deg, 12);
  EXPECT_TRUE(u.channel && u.channel->se);
  EXPECT_FALSE(u.rotation_deg);

  try {
    ParseZeissMetadata("AP_WD\nWD = far mm\n", "c.tif");
    FAIL() << "a bad number was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.tif: field AP_WD = 'far mm' is not a number"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseZeissMetadata("AP_WD\nWD = 8 furlongs\n", "d.tif"), InputError);
}

TEST(VendorMetadata, ThermoFisherIniInSiUnits) {
  const std::string fei =
      "[User]\r\nDate=12/17/2026\r\nTime=10:11:12 AM\r\n[Beam]\r\nHV=10000\r\n[Stage]\r\n"
      "StageT=0.17453292519943295\r\nStageR=-1.5707963267948966\r\nWorkingDistance=0.0101\r\n"
      "[Scan]\r\nPixelWidth=2.5e-08\r\nPixelHeight=2.5e-08\r\n[Detectors]\r\nName=CBS\r\n"
      "Mode=B\r\n[Image]\r\nResolutionX=1536\r\nResolutionY=1024\r\n[PrivateFei]\r\n"
      "DatabarHeight=70\r\n[EBeam]\r\nTiltCorrectionIsOn=yes\r\n";
  const AcquisitionMetadata m = ParseThermoFisherMetadata(fei, "f.tif");
  EXPECT_DOUBLE_EQ(*m.pixel_size_um, 0.025);
  EXPECT_NEAR(*m.tilt_deg, 10, 1e-12);
  EXPECT_NEAR(*m.rotation_deg, -90, 1e-12);
  EXPECT_DOUBLE_EQ(*m.working_distance_mm, 10.1);
  EXPECT_DOUBLE_EQ(*m.voltage_kv, 10);
  EXPECT_EQ(*m.data_bar_rows, 70);
  EXPECT_EQ(*m.image_height, 1024);
  EXPECT_TRUE(*m.tilt_correction);
  EXPECT_EQ(m.channel->Name(), "Q2");
  const AcquisitionMetadata etd =
      ParseThermoFisherMetadata("[Detectors]\nName=ETD\nMode=SE\n", "g");
  EXPECT_TRUE(etd.channel && etd.channel->se);
  EXPECT_THROW(ParseThermoFisherMetadata("[Scan]\nPixelWidth=1e-8\nPixelHeight=2e-8\n", "h"),
               InputError);
}

// What FormatMetadata writes, each vendor's parser reads back.
// Hitachi and JEOL sidecars as their software writes them.
TEST(VendorMetadata, HitachiAndJeolSidecars) {
  const AcquisitionMetadata h = ParseHitachiMetadata(
      "[SemImageFile]\r\nInstructName=SU8230\r\nDataSize=1280x960\r\nPixelSize=19.84375\r\n"
      "SignalName=SE(U)\r\nAcceleratingVoltage=5000 Volt\r\nWorkingDistance=8000 um\r\n"
      "StagePositionR=0.5\r\nStagePositionT=-10\r\n",
      "h.txt");
  EXPECT_DOUBLE_EQ(*h.pixel_size_um, 0.01984375);
  EXPECT_DOUBLE_EQ(*h.tilt_deg, -10);
  EXPECT_DOUBLE_EQ(*h.rotation_deg, 0.5);
  EXPECT_DOUBLE_EQ(*h.working_distance_mm, 8);
  EXPECT_DOUBLE_EQ(*h.voltage_kv, 5);
  EXPECT_EQ(*h.image_width, 1280);
  EXPECT_TRUE(h.channel && h.channel->se);
  const AcquisitionMetadata j = ParseJeolMetadata(
      "$CM_FORMAT JEOL/SEM\n$CM_SIGNAL BEI2\n$CM_FULL_SIZE 1280 960\n$$SM_MICRON_BAR 128\n"
      "$$SM_MICRON_MARKER 10um\n$CM_ACCEL_VOLT 15.0\n",
      "j.txt");
  EXPECT_DOUBLE_EQ(*j.pixel_size_um, 10.0 / 128);
  EXPECT_EQ(*j.image_height, 960);
  EXPECT_DOUBLE_EQ(*j.voltage_kv, 15);
  EXPECT_EQ(j.channel->Name(), "Q2");
  EXPECT_FALSE(j.tilt_deg);
  EXPECT_EQ(SidecarVendor("x\n[SemImageFile]\n"), Vendor::kHitachi);
  EXPECT_EQ(SidecarVendor("$CM_FORMAT JEOL/SEM\n"), Vendor::kJeol);
  EXPECT_EQ(SidecarVendor("[MAIN]\nPixelSizeX=1e-8\n"), Vendor::kTescan);
  EXPECT_FALSE(SidecarVendor("notes about the sample"));
}

// Times as the vendors write them, to seconds: differences across formats and days agree.
TEST(VendorMetadata, AcquisitionTimesInTheVendorsFormats) {
  const double t = *AcquisitionSeconds("2026-12-17 10:11:12");
  EXPECT_DOUBLE_EQ(t, 20804 * 86400.0 + 10 * 3600 + 11 * 60 + 12);  // 2026-12-17 is day 20804
  EXPECT_DOUBLE_EQ(*AcquisitionSeconds("17 Dec 2026 10:11:12"), t);
  EXPECT_DOUBLE_EQ(*AcquisitionSeconds("12/17/2026 10:11:12 AM"), t);
  EXPECT_DOUBLE_EQ(*AcquisitionSeconds("17.12.2026 10:11:12"), t);
  EXPECT_DOUBLE_EQ(*AcquisitionSeconds("2026/12/17 22:11:12"), t + 12 * 3600);
  EXPECT_DOUBLE_EQ(*AcquisitionSeconds("12/17/2026 10:11:12 PM"), t + 12 * 3600);
  EXPECT_DOUBLE_EQ(*AcquisitionSeconds("2026-12-18 00:00:30") - t, 13 * 3600 + 48 * 60 + 48 + 30);
  EXPECT_DOUBLE_EQ(*AcquisitionSeconds("12:30 AM"), 30 * 60);
  EXPECT_DOUBLE_EQ(*AcquisitionSeconds("2024-03-01 00:00:00") - *AcquisitionSeconds("2024-02-28 "
                                                                                    "00:00:00"),
                   2 * 86400.0);  // a leap year
  EXPECT_FALSE(AcquisitionSeconds("17 Dec 2026"));
  EXPECT_FALSE(AcquisitionSeconds(""));
  EXPECT_FALSE(AcquisitionSeconds("25:61:00"));
}

TEST(VendorMetadata, FormatThenParseIsTheSame) {
  for (const Vendor vendor :
       {Vendor::kZeiss, Vendor::kThermoFisher, Vendor::kTescan, Vendor::kHitachi, Vendor::kJeol}) {
    for (const Channel channel : {Channel{true, 0}, Channel{false, 1}, Channel{false, 3}}) {
      AcquisitionMetadata m;
      m.vendor = vendor;
      m.pixel_size_um = 0.123456789012;
      m.tilt_deg = -37.5;
      m.rotation_deg = 90;
      m.working_distance_mm = 7.25;
      m.voltage_kv = 3;
      m.magnification = 2500;
      m.image_width = 640;
      m.image_height = 480;
      m.data_bar_rows = 40;
      m.channel = channel;
      const AcquisitionMetadata back = ParseMetadata(vendor, FormatMetadata(m), "x");
      SCOPED_TRACE(std::string(ToString(vendor)) + " " + channel.Name());
      EXPECT_NEAR(*back.pixel_size_um, *m.pixel_size_um, 1e-12);
      if (vendor != Vendor::kJeol) {  // JEOL's text holds no stage position
        EXPECT_NEAR(*back.tilt_deg, *m.tilt_deg, 1e-9);
        EXPECT_NEAR(*back.rotation_deg, *m.rotation_deg, 1e-9);
      }
      EXPECT_NEAR(*back.working_distance_mm, *m.working_distance_mm, 1e-12);
      EXPECT_NEAR(*back.voltage_kv, 3, 1e-12);
      ASSERT_TRUE(back.channel);
      EXPECT_EQ(back.channel->Name(), channel.Name());
      if (vendor == Vendor::kThermoFisher || vendor == Vendor::kTescan) {
        EXPECT_EQ(*back.data_bar_rows, 40);
      } else {
        EXPECT_EQ(*back.image_height, 480);  // the data bar lies below the recorded size
      }
    }
  }
}

// Vendor software writes Latin-1 (a Windows user's "Détecteur", ZEISS's °): every field comes
// out as UTF-8, so that the import report, a JSON document, can hold it. A byte that is not
// UTF-8 in the time or the detector name was an internal error after the output was taken.
TEST(VendorMetadata, LatinOneTextComesOutAsUtf8) {
  EXPECT_EQ(AsUtf8("D\xe9tecteur \xb5m"), "D\xc3\xa9tecteur \xc2\xb5m");
  EXPECT_EQ(AsUtf8("D\xc3\xa9j\xc3\xa0"), "D\xc3\xa9j\xc3\xa0");  // UTF-8 stays as it is
  EXPECT_FALSE(IsUtf8("\xc3"));                                   // cut short
  EXPECT_FALSE(IsUtf8("\xc0\xaf"));                               // overlong
  EXPECT_FALSE(IsUtf8("\xed\xa0\x80"));                           // a surrogate
  int vendors = 0;
  for (const Vendor vendor :
       {Vendor::kZeiss, Vendor::kThermoFisher, Vendor::kTescan, Vendor::kHitachi, Vendor::kJeol}) {
    AcquisitionMetadata m;
    m.vendor = vendor;
    m.pixel_size_um = 0.1;
    m.tilt_deg = 10;
    m.rotation_deg = 0;
    m.working_distance_mm = 8;
    m.voltage_kv = 5;
    m.channel = Channel{true, 0};
    m.image_width = 64;
    m.image_height = 48;
    m.acquired = "17.12.2026 11:00:00";
    if (ParseMetadata(vendor, FormatMetadata(m), "x").acquired.empty()) continue;
    m.acquired = "17.12.2026 11:00:00 \xe9t\xe9";
    const AcquisitionMetadata back = ParseMetadata(vendor, FormatMetadata(m), "x");
    SCOPED_TRACE(std::string(ToString(vendor)));
    EXPECT_NE(back.acquired.find("\xc3\xa9t\xc3\xa9"), std::string::npos) << back.acquired;
    for (const auto& [key, value] : back.fields) EXPECT_TRUE(IsUtf8(value)) << key;
    EXPECT_NEAR(*back.tilt_deg, 10, 1e-9);
    ++vendors;
  }
  EXPECT_GE(vendors, 4);
}

// Two segments On in a ZEISS file: which one the image is, is not guessed.
TEST(VendorMetadata, TwoSegmentsOnIsAConflictNotAChannel) {
  AcquisitionMetadata m;
  m.pixel_size_um = 0.1;
  m.image_width = 64;
  m.image_height = 48;
  m.channel = Channel{false, 1};
  std::string text = FormatMetadata(m);
  text.replace(text.find("Q3 = Off"), 8, "Q3 = On");
  const AcquisitionMetadata back = ParseZeissMetadata(text, "x");
  EXPECT_FALSE(back.channel);
  EXPECT_EQ(back.channel_conflict, "DP_4QBSD_Q1, DP_4QBSD_Q3 are all On");
}

// A size beyond any image (a corrupt field) is refused, not cast (undefined behaviour, found
// by the tiff fuzz target).
TEST(VendorMetadata, SizesBeyondAnyImageAreRefused) {
  for (const char* field : {"ResolutionY=1e300", "ResolutionX=-4", "ResolutionY=12.5"}) {
    const std::string text =
        std::string("[Scan]\r\nPixelWidth=1e-7\r\n[Image]\r\n") + field + "\r\n";
    try {
      ParseThermoFisherMetadata(text, "x.tif");
      ADD_FAILURE() << field;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("not a whole number of pixels"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace semfield
