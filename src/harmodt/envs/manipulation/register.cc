// Registration of the manipulation suite (mt5, mt10, mt30, mt50). Filled by the manipulation issue.
#include "harmodt/envs/builtin.h"

namespace harmodt::envs {
void RegisterManipulationFamilies() {}
}  // namespace harmodt::envs
