// Grouped configuration: each component owns a `struct FooConfig` with defaults and a
// `template <class V> void Visit(V& v)` listing its fields (name, member, one-line doc). From
// that one list this file derives JSON I/O, `--set group.key=value` overrides and flag help, so
// a new field is declared once. Unknown keys and unparsable values are UsageErrors naming the key.
#pragma once
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <vector>

#include "harmodt/core/error.h"

namespace harmodt::core {

// One field as seen by the generic code.
struct FieldInfo {
  std::string key;  // "group.name"
  std::string doc;
  std::string value;  // current value as text
};

namespace detail {

template <typename T>
std::string ToText(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return v;
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
    return s;
  } else {
    return nlohmann::json(v).dump();
  }
}

// Parses `text` into `out`; throws UsageError naming `key` on failure.
void FromText(const std::string& key, const std::string& text, bool& out);
void FromText(const std::string& key, const std::string& text, int& out);
void FromText(const std::string& key, const std::string& text, int64_t& out);
void FromText(const std::string& key, const std::string& text, double& out);
void FromText(const std::string& key, const std::string& text, std::string& out);
void FromText(const std::string& key, const std::string& text, std::vector<int>& out);

}  // namespace detail

// Visitor that writes every field of a group into a JSON object.
struct ToJsonVisitor {
  nlohmann::json& j;
  template <typename T>
  void operator()(const char* name, T& v, const char* /*doc*/) {
    j[name] = v;
  }
};

// Visitor that reads fields present in a JSON object; unknown keys are reported by the caller.
struct FromJsonVisitor {
  const nlohmann::json& j;
  std::string group;
  template <typename T>
  void operator()(const char* name, T& v, const char* /*doc*/) {
    if (!j.contains(name)) return;
    try {
      v = j.at(name).get<T>();
    } catch (const std::exception& e) {
      FailUsage("config key '{}.{}': wrong type ({})", group, name, e.what());
    }
  }
};

// Visitor that applies one override `name=text` if the name matches.
struct SetVisitor {
  const std::string& group;
  const std::string& name;
  const std::string& text;
  bool found = false;
  template <typename T>
  void operator()(const char* n, T& v, const char* /*doc*/) {
    if (name != n) return;
    detail::FromText(group + "." + name, text, v);
    found = true;
  }
};

// Visitor that collects FieldInfo for help and listings.
struct ListVisitor {
  const std::string& group;
  std::vector<FieldInfo>& out;
  template <typename T>
  void operator()(const char* n, T& v, const char* doc) {
    out.push_back({group + "." + n, doc, detail::ToText(v)});
  }
};

// Names of the fields of a group (for unknown-key checks).
struct NamesVisitor {
  std::vector<std::string>& out;
  template <typename T>
  void operator()(const char* n, T&, const char*) {
    out.emplace_back(n);
  }
};

template <typename Group>
nlohmann::json GroupToJson(Group& g) {
  nlohmann::json j = nlohmann::json::object();
  ToJsonVisitor v{j};
  g.Visit(v);
  return j;
}

// Reads `j` into `g`; any key of `j` that `g` does not have is a UsageError naming it.
template <typename Group>
void GroupFromJson(const std::string& group, const nlohmann::json& j, Group& g) {
  HARMODT_REQUIRE(j.is_object(), "config group '{}' must be an object", group);
  std::vector<std::string> names;
  NamesVisitor nv{names};
  g.Visit(nv);
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const auto& n : names) known = known || n == it.key();
    HARMODT_REQUIRE(known, "unknown config key '{}.{}'", group, it.key());
  }
  FromJsonVisitor v{j, group};
  g.Visit(v);
}

// Applies `name=text` to group `g`; returns false when the group has no such field.
template <typename Group>
bool GroupSet(const std::string& group, Group& g, const std::string& name, const std::string& text) {
  SetVisitor v{group, name, text};
  g.Visit(v);
  return v.found;
}

template <typename Group>
void GroupList(const std::string& group, Group& g, std::vector<FieldInfo>& out) {
  ListVisitor v{group, out};
  g.Visit(v);
}

// Splits "a.b=c" into ("a", "b", "c"); UsageError naming the flag when malformed.
struct Override {
  std::string group, name, value;
};
Override ParseOverride(const std::string& text);

// Parses the JSON file `path`; UsageError naming `flag` and the file when it cannot be opened or
// is not valid JSON.
nlohmann::json ReadJsonFile(const std::string& path, const std::string& flag);

}  // namespace harmodt::core
