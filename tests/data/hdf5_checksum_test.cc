// The checksum header (hdf5_checksum.h): a damaged header must never turn the CRC check off, its
// size field gives correct details when it is out of range, and only a file without any user
// block (as h5py writes) is read unsealed.
#include "harmodt/data/hdf5_checksum.h"

#include <hdf5.h>

#include <cctype>

#include "data_test_util.h"
#include "harmodt/data/hdf5_io.h"

namespace harmodt::data {
namespace {

using testing::ExpectUsageError;
using testing::TempDir;

// Bytes of the header's lines as SealHdf5Checksum writes them.
constexpr size_t kPayloadField = 28 + 14;    // after the magic line and "payload_bytes "
constexpr size_t kHeaderEnd = 28 + 35 + 15;  // magic, payload_bytes and crc32 lines
constexpr size_t kCrcField = 28 + 35 + 6;    // after "crc32 "

std::string Message(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const core::UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(Hdf5Checksum, EveryDamagedHeaderByteIsRefused) {
  TempDir dir;
  const std::string path = dir.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(51));
  const std::string good = testing::ReadFile(path);
  ASSERT_EQ(good.compare(0, 28, "harmodt-dataset checksum v1\n"), 0);
  int refused = 0, cases = 0;
  for (size_t i = 0; i < static_cast<size_t>(kUserBlockBytes); ++i) {
    for (unsigned mask : {0x01u, 0x20u, 0x80u, 0xffu}) {
      std::string bad = good;
      bad[i] = static_cast<char>(bad[i] ^ mask);
      testing::WriteFile(path, bad);
      ++cases;
      const std::string m = Message([&] { ReadHdf5(path); });
      if (m.empty()) {
        ADD_FAILURE() << "byte " << i << " ^ " << mask << " was read";
        continue;
      }
      ++refused;
      EXPECT_NE(m.find(path), std::string::npos) << m;
      // Refused by the header check itself, before libhdf5 parses anything.
      const bool header = m.find("damaged checksum header") != std::string::npos ||
                          m.find("checksum mismatch") != std::string::npos ||
                          m.find("truncated") != std::string::npos ||
                          m.find("bytes more") != std::string::npos;
      EXPECT_TRUE(header) << "byte " << i << ": " << m;
    }
  }
  EXPECT_EQ(refused, cases);
  // The magic's first byte is the hard case: it used to make the file "unsealed".
  std::string bad = good;
  bad[0] ^= 0x01;
  bad[good.size() - 100] ^= 0x40;  // and a data flip the CRC would have caught
  testing::WriteFile(path, bad);
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "damaged checksum header", "user block", "reseal"});
}

// Rewrites the 20-digit payload_bytes field of the sealed file `path`.
void SetPayloadField(const std::string& path, const std::string& digits) {
  std::string b = testing::ReadFile(path);
  b.replace(kPayloadField, 20, digits);
  testing::WriteFile(path, b);
}

TEST(Hdf5Checksum, PayloadBytesOutOfRangeIsReportedAsSuch) {
  TempDir dir;
  const std::string path = dir.File("d.h5");
  WriteHdf5(path, testing::MakeDataset(52));
  const std::string good = testing::ReadFile(path);
  const std::string size = std::to_string(good.size());
  // Overflowing or wrapping values used to read as "file is truncated (1091031 of 511 bytes)".
  for (const char* v :
       {"18446744073709551615", "18446744073709551104", "99999999999999999999", "09223372036854775807"}) {
    testing::WriteFile(path, good);
    SetPayloadField(path, v);
    ExpectUsageError(
        [&] { ReadHdf5(path); },
        {path, "payload_bytes " + std::string(v) + " is out of range for a file of " + size + " bytes"});
  }
  testing::WriteFile(path, good);
  SetPayloadField(path, "-0000000000000000001");
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "damaged checksum header", "payload_bytes field",
                                             "-0000000000000000001", "not 20 decimal digits"});
  // A size field that is wrong while the CRC matches the content: the header is damaged.
  testing::WriteFile(path, good);
  SetPayloadField(path, "00000000000000000001");
  ExpectUsageError([&] { ReadHdf5(path); },
                   {path, "damaged checksum header", "payload_bytes 1 does not match",
                    std::to_string(good.size() - kUserBlockBytes)});
  // A real truncation still says so, with the right figures.
  testing::WriteFile(path, good.substr(0, good.size() - 10));
  const std::string m = Message([&] { ReadHdf5(path); });
  EXPECT_NE(m.find("file is truncated (" + std::to_string(good.size() - 10) + " of " + size + " bytes)"),
            std::string::npos)
      << m;
  // And a flipped CRC digit (still hex) is a mismatch.
  std::string crc = good;
  crc[kCrcField] = crc[kCrcField] == '0' ? '1' : '0';
  testing::WriteFile(path, crc);
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "checksum mismatch"});
  std::string upper = good;
  for (size_t i = kCrcField; i < kCrcField + 8; ++i) upper[i] = static_cast<char>(std::toupper(upper[i]));
  if (upper != good) {  // 'a'..'f' as 'A'..'F' is not what the writer writes
    testing::WriteFile(path, upper);
    ExpectUsageError([&] { ReadHdf5(path); }, {path, "damaged checksum header", "crc32"});
  }
  // Padding after the header must stay zero.
  std::string pad = good;
  pad[kHeaderEnd + 3] = 'x';
  testing::WriteFile(path, pad);
  ExpectUsageError([&] { ReadHdf5(path); }, {path, "damaged checksum header", "byte 81", "expected 0"});
}

TEST(Hdf5Checksum, OnlyAFileWithoutUserBlockIsReadUnsealed) {
  TempDir dir;
  const Dataset ds = testing::MakeDataset(53);
  // As h5py writes it: the superblock at offset 0.
  const std::string plain = dir.File("plain.h5");
  WriteHdf5(plain, ds, WriteHdf5Options{/*seal=*/false});
  const std::string bytes = testing::ReadFile(plain);
  ASSERT_EQ(bytes.compare(0, 4, "\x89HDF"), 0);
  EXPECT_FALSE(VerifyHdf5Checksum(plain));
  testing::ExpectSameDataset(ds, ReadHdf5(plain));
  // A user block of another tool (here: zeros) with the HDF5 data at 512 is not a harmodt header.
  const std::string zeroed = dir.File("zeroed.h5");
  WriteHdf5(zeroed, ds);
  std::string z = testing::ReadFile(zeroed);
  std::fill(z.begin(), z.begin() + kUserBlockBytes, '\0');
  testing::WriteFile(zeroed, z);
  ExpectUsageError([&] { ReadHdf5(zeroed); },
                   {zeroed, "damaged checksum header", "512-byte user block", "reseal"});
  // ... and the repair path (no checksum check) still reads it, isolated like any unsealed file.
  testing::ExpectSameDataset(ds, ReadHdf5(zeroed, ReadHdf5Options{/*verify_checksum=*/false}));
  // A 1024-byte user block is found as well.
  const std::string big = dir.File("ub1024.h5");
  const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_userblock(fcpl, 1024);
  H5Fclose(H5Fcreate(big.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT));
  H5Pclose(fcpl);
  ExpectUsageError([&] { ReadHdf5(big); }, {big, "damaged checksum header", "1024-byte user block"});
  // Text is still "not an HDF5 file", not a damaged header.
  testing::WriteFile(dir.File("t.h5"), std::string(600, 'x'));
  ExpectUsageError([&] { ReadHdf5(dir.File("t.h5")); }, {"not an HDF5 file"});
}

}  // namespace
}  // namespace harmodt::data
