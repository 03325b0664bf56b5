// The C API (harmodt_infer.h) over infer::Policy: exceptions become -1 and a stored message.
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "harmodt/infer/harmodt_infer.h"
#include "harmodt/infer/policy.h"

struct hdtp_policy {
  std::unique_ptr<harmodt::infer::Policy> policy;
  std::string error;
};

namespace {

template <class F>
int Guard(hdtp_policy* p, F&& f) {
  if (!p) return -1;
  try {
    f();
    p->error.clear();
    return 0;
  } catch (const std::exception& e) {
    p->error = e.what();
    return -1;
  }
}

}  // namespace

extern "C" {

hdtp_policy* hdtp_load(const char* path, int batch, char* err, size_t err_len) {
  try {
    auto p = std::make_unique<hdtp_policy>();
    p->policy =
        std::make_unique<harmodt::infer::Policy>(harmodt::infer::Policy::Load(path ? path : "", batch));
    return p.release();
  } catch (const std::exception& e) {
    if (err && err_len) std::snprintf(err, err_len, "%s", e.what());
    return nullptr;
  }
}

void hdtp_free(hdtp_policy* p) { delete p; }
int hdtp_obs_dim(const hdtp_policy* p) { return p ? p->policy->obs_dim() : -1; }
int hdtp_act_dim(const hdtp_policy* p) { return p ? p->policy->act_dim() : -1; }
int hdtp_batch(const hdtp_policy* p) { return p ? p->policy->batch() : -1; }
int hdtp_reset(hdtp_policy* p, int batch) {
  return Guard(p, [&] { p->policy->Reset(batch); });
}
int hdtp_act(hdtp_policy* p, const float* obs, const double* reward, float* action) {
  return Guard(p, [&] {
    if (!obs || !action) throw harmodt::infer::Error("hdtp_act: obs and action must not be NULL");
    p->policy->Act(obs, reward, action);
  });
}
int hdtp_set_target_return(hdtp_policy* p, double target) {
  return Guard(p, [&] { p->policy->set_target_return(target); });
}
const char* hdtp_last_error(const hdtp_policy* p) { return p ? p->error.c_str() : "null policy"; }
int hdtp_set_blas_threads(int threads) { return harmodt::infer::SetBlasThreads(threads) ? 0 : -1; }

}  // extern "C"
