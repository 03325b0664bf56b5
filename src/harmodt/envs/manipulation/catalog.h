// The catalog of implemented manipulation tasks (name -> factory) and the suite lists of the
// facts sheet (v2 order, the paper's MT50 order, MT10).
#pragma once
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "harmodt/envs/manipulation/task.h"

namespace harmodt::envs::manip {

using TaskMaker = std::function<std::unique_ptr<Task>()>;
using TaskTable = std::map<std::string, TaskMaker>;

// All implemented tasks by name.
const TaskTable& Catalog();
// A new task object; throws std::out_of_range naming the task when it is not implemented.
std::unique_ptr<Task> MakeTask(const std::string& name);

// Suite orders (facts sheet): the paper's MT50 order (MT5/MT30 are its first 5/30) and MT10.
const std::vector<std::string>& PaperMt50Order();
const std::vector<std::string>& Mt10Tasks();

// Per-family adders (one file per fixture family).
void AddPuckTasks(TaskTable& t);
void AddDrawerTasks(TaskTable& t);
void AddDoorTasks(TaskTable& t);
void AddWindowTasks(TaskTable& t);
void AddButtonTasks(TaskTable& t);
void AddPegTasks(TaskTable& t);
void AddHandleTasks(TaskTable& t);
void AddObjectTasks(TaskTable& t);
void AddRotaryTasks(TaskTable& t);
void AddHammerTask(TaskTable& t);
void AddStickTasks(TaskTable& t);

}  // namespace harmodt::envs::manip
