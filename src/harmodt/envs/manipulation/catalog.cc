// Catalog of implemented manipulation tasks and the suite orders of the facts sheet.
#include "harmodt/envs/manipulation/catalog.h"

#include <stdexcept>

namespace harmodt::envs::manip {

const TaskTable& Catalog() {
  static const TaskTable table = [] {
    TaskTable t;
    AddPuckTasks(t);
    AddDrawerTasks(t);
    AddDoorTasks(t);
    AddWindowTasks(t);
    AddButtonTasks(t);
    AddPegTasks(t);
    AddHandleTasks(t);
    AddObjectTasks(t);
    AddRotaryTasks(t);
    AddHammerTask(t);
    AddStickTasks(t);
    return t;
  }();
  return table;
}

std::unique_ptr<Task> MakeTask(const std::string& name) {
  auto it = Catalog().find(name);
  if (it == Catalog().end()) throw std::out_of_range("manipulation task '" + name + "' is not implemented");
  return it->second();
}

const std::vector<std::string>& PaperMt50Order() {
  static const std::vector<std::string> order = {"basketball",
                                                 "bin-picking",
                                                 "button-press-topdown",
                                                 "button-press",
                                                 "button-press-wall",
                                                 "coffee-button",
                                                 "coffee-pull",
                                                 "coffee-push",
                                                 "dial-turn",
                                                 "disassemble",
                                                 "door-close",
                                                 "door-lock",
                                                 "door-open",
                                                 "door-unlock",
                                                 "hand-insert",
                                                 "drawer-close",
                                                 "drawer-open",
                                                 "faucet-open",
                                                 "faucet-close",
                                                 "handle-press-side",
                                                 "handle-press",
                                                 "handle-pull-side",
                                                 "handle-pull",
                                                 "lever-pull",
                                                 "peg-insert-side",
                                                 "pick-place-wall",
                                                 "pick-out-of-hole",
                                                 "reach",
                                                 "push-back",
                                                 "push",
                                                 "pick-place",
                                                 "plate-slide",
                                                 "plate-slide-side",
                                                 "plate-slide-back",
                                                 "plate-slide-back-side",
                                                 "soccer",
                                                 "push-wall",
                                                 "shelf-place",
                                                 "sweep-into",
                                                 "sweep",
                                                 "window-open",
                                                 "window-close",
                                                 "assembly",
                                                 "button-press-topdown-wall",
                                                 "hammer",
                                                 "peg-unplug-side",
                                                 "reach-wall",
                                                 "stick-push",
                                                 "stick-pull",
                                                 "box-close"};
  return order;
}

const std::vector<std::string>& Mt10Tasks() {
  static const std::vector<std::string> mt10 = {
      "reach",       "push",         "pick-place",           "door-open",
      "drawer-open", "drawer-close", "button-press-topdown", "peg-insert-side",
      "window-open", "window-close"};
  return mt10;
}

}  // namespace harmodt::envs::manip
