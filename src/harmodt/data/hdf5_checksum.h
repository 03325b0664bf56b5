// Whole-file integrity check for harmodt HDF5 files: a 512-byte HDF5 user block holds the payload
// size and a CRC-32 of everything after it, so truncation and bit flips are caught before libhdf5
// parses (possibly corrupted) metadata. Other HDF5 tools skip the user block.
#pragma once
#include <string>

namespace harmodt::data {

constexpr int kUserBlockBytes = 512;

// Writes the checksum header into the user block of `path` (which must have been created with a
// kUserBlockBytes user block) and fsyncs it. Throws UsageError on I/O failure.
void SealHdf5Checksum(const std::string& path);

// Returns true if `path` carries a harmodt checksum header that matches its content, false if it
// has no user block at all (the HDF5 superblock at offset 0, as h5py writes) or is not HDF5 (no
// superblock signature and no harmodt magic; the caller reports that). A user block that is not
// exactly a valid harmodt header (a damaged magic, field or padding byte) is refused, so damage
// cannot turn the CRC check off. Throws UsageError (damaged header, truncated, extra bytes,
// checksum mismatch, unreadable) naming the file, with a hint.
bool VerifyHdf5Checksum(const std::string& path);

}  // namespace harmodt::data
