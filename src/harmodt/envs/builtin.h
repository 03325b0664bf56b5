// Registration hooks of the built-in families, called once by the registry on first use
// (explicit calls, because static-initialiser registration is dropped from static libraries).
#pragma once

namespace harmodt::envs {
void RegisterLocomotionFamilies();    // locomotion/register.cc: cheetah-dir, cheetah-vel, ant-dir
void RegisterManipulationFamilies();  // manipulation/register.cc: mt50/<task>, mt5, mt10, mt30, mt50
}  // namespace harmodt::envs
