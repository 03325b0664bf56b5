// harmodt study FILE: runs (or, with --plan, lists) a study declared in one file (study/study.h,
// docs/study.md); harmodt provenance: the build, machine, kernel set and numerics fingerprint.
#include <cstdio>
#include <memory>

#include "commands.h"
#include "harmodt/core/atomic_file.h"
#include "harmodt/core/torch_setup.h"
#include "harmodt/study/provenance.h"
#include "harmodt/study/study.h"

namespace harmodt::cli {

void AddStudyCommand(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto o = std::make_shared<study::StudyOptions>();
  auto* c =
      app.add_subcommand("study", "run a study declared in one file: data, methods x seeds, evaluations");
  c->add_option("FILE", *file, "the study file (results/<study>/study.json)")->required();
  c->add_flag("--plan", o->plan, "list every run with its state (done, partial, todo); run nothing");
  c->add_flag("--allow-mixed-numerics", o->allow_mixed_numerics,
              "add runs although this build's numerics fingerprint differs from the study's runs'");
  c->add_flag("--data-only", o->data_only, "collect the study's data, then stop");
  c->add_option("--only", o->only, "only the runs whose id (<data>/<method>/s<seed>) contains this text");
  c->add_option("--exe", o->exe, "the harmodt binary the children run (default: this one)");
  c->callback([file, o]() { study::RunStudy(*file, *o); });
}

void AddProvenanceCommand(CLI::App& app) {
  auto threads = std::make_shared<int>(1);
  auto json = std::make_shared<bool>(false);
  auto skip = std::make_shared<bool>(false);
  auto out = std::make_shared<std::string>();
  auto* c = app.add_subcommand(
      "provenance",
      "print this build's commit, the machine, the BLAS kernel set and the numerics fingerprint");
  c->add_option("--threads", *threads, "intra-op threads of the fingerprint's training")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  c->add_flag("--json", *json, "print one JSON object");
  c->add_flag("--no-fingerprint", *skip, "skip the fingerprint's two short trainings");
  c->add_option("--out", *out, "also write the JSON object to this file");
  c->callback([threads, json, skip, out]() {
    core::ConfigureTorch(*threads);
    const nlohmann::ordered_json p = study::Provenance(*threads, !*skip);
    if (!out->empty()) core::WriteFileAtomic(*out, [&](std::ostream& os) { os << p.dump(2) << "\n"; });
    if (*json) {
      std::printf("%s\n", p.dump(2).c_str());
      return;
    }
    std::printf(
        "commit       %s%s\nbuild        %s, %s\nhost         %s\ncpu          %s\nblas         %s\n"
        "threads      %d (OpenMP wait %s)\n",
        p["build"]["commit"].get<std::string>().c_str(), p["build"]["dirty"].get<bool>() ? " (dirty)" : "",
        p["build"]["build_type"].get<std::string>().c_str(),
        p["build"]["compiler"].get<std::string>().c_str(), p["machine"]["host"].get<std::string>().c_str(),
        p["machine"]["cpu_model"].get<std::string>().c_str(), p["blas"].get<std::string>().c_str(), *threads,
        p["omp_wait_policy"].get<std::string>().c_str());
    if (p.contains("fingerprint"))
      std::printf("fingerprint  %s\n", p["fingerprint"].get<std::string>().c_str());
  });
}

}  // namespace harmodt::cli
