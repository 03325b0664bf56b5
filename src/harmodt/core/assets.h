// Embedded assets (MJCF models and other files under assets/), compiled into the binary so an
// installed harmodt works from any folder. Files on disk win when HARMODT_ASSETS points at a
// folder, so a model can be edited without rebuilding.
#pragma once
#include <map>
#include <string>

namespace harmodt::core {

// All embedded files, keyed by path relative to assets/ (e.g. "mjcf/half_cheetah.xml").
const std::map<std::string, std::string>& EmbeddedAssets();

// The text of asset `rel`: from $HARMODT_ASSETS/rel if that env var is set and the file exists,
// else the embedded copy. Throws UsageError naming `rel` when neither exists.
std::string ReadAsset(const std::string& rel);

}  // namespace harmodt::core
