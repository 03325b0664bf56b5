// Where a number came from: the build (commit, dirty tree, build type, compiler), the machine (host,
// CPU model and flags), the BLAS kernel set and threads, and a numerics fingerprint: a hash of the
// parameters and masks after a short fixed training run, so that two builds that train identically
// are recognised as such and a change of numerics is caught.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace harmodt::study {

// The compiled-in build facts: {"commit", "dirty", "build_type", "compiler"}.
nlohmann::ordered_json BuildInfo();

// This machine: {"host", "cpu_model", "cpu_flags", "cores"} (from /proc/cpuinfo and gethostname).
nlohmann::ordered_json MachineInfo();

// The hash (16 hex digits, FNV-1a 64) of the parameters and task masks after 20 iterations of
// HarmoDT-F (a mask update at iteration 10) and 20 of MTBC at the small preset on the built-in
// synthetic tasks, with `threads` intra-op threads in this process's BLAS kernel set. Runs in about
// a second. Equal fingerprints: the same floating-point results on the study's training paths.
std::string NumericsFingerprint(int threads);

// Everything above plus {"blas", "threads", "omp_wait_policy"}; "fingerprint" unless skipped.
nlohmann::ordered_json Provenance(int threads, bool fingerprint = true);

// FNV-1a 64 of a file's bytes, as 16 hex digits (a dataset's identity in provenance.json). Throws
// UsageError naming the file when it cannot be read.
std::string FileHash(const std::string& path);

// The time now in UTC, ISO 8601 ("2026-12-23T19:30:58Z").
std::string UtcNow();

}  // namespace harmodt::study
