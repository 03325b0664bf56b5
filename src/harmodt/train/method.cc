#include "harmodt/train/method.h"

#include "harmodt/core/error.h"

namespace harmodt::train {

MethodSpec ParseMethod(const std::string& name) {
  MethodSpec m;
  m.name = name;
  if (name == "harmodt-f") {
    m.masked = m.update_masks = true;
    m.importance = masks::Importance::kFisher;
  } else if (name == "harmodt-m") {
    m.masked = m.update_masks = true;
    m.importance = masks::Importance::kMagnitude;
  } else if (name == "harmodt-r") {
    m.masked = true;
  } else if (name == "prompt-dt") {
  } else if (name == "mtdt") {
    m.prompt = false;
    m.task_id = true;
  } else if (name == "mtbc") {
    m.prompt = false;
    m.task_id = true;
    m.returns = false;
  } else {
    core::FailUsage("--method '{}': expected harmodt-f, harmodt-m, harmodt-r, prompt-dt, mtdt or mtbc", name);
  }
  return m;
}

}  // namespace harmodt::train
