// harmodt_infer: an exported policy (.hdtp, policy_file.h) acting without LibTorch. The same
// forward as PromptDTImpl::ActLast (model/prompt_dt.h) with the prompt's keys and values read from
// the file: float32; every product (linear layers, attention scores and outputs) on the packed kernel
// of gemm.h, the softmax and LayerNorm in plain loops. Work that does not change between calls is not
// redone: the first block's queries, keys and values of the window's tokens are kept (each depends on
// its own token only), and the last block computes only the last token's query.
//
// Stateful, like the evaluator (eval/evaluator.h): Reset starts `batch` episodes, and each Act
// call takes the rows' raw observations and the rewards of their previous actions and returns
// their next actions. The policy keeps the last K steps (normalised states, actions, returns-to-go
// starting at target / scale and falling by reward / scale, timesteps). All rows step together.
#pragma once
#include <string>
#include <vector>

#include "harmodt/infer/gemm.h"
#include "harmodt/infer/policy_file.h"

namespace harmodt::infer {

// Sets the BLAS threads of the process (OpenBLAS's openblas_set_num_threads; a no-op with another
// BLAS). One action is too small to split: with the OpenMP default, two threads on a busy machine
// made a 500-step episode 16x slower (docs/export.md). Returns false when the BLAS has no such call.
bool SetBlasThreads(int threads);

class Policy {
 public:
  explicit Policy(PolicyFile file, int batch = 1);  // Error when the file's arrays do not fit its model
  static Policy Load(const std::string& path, int batch = 1) { return Policy(ReadPolicyFile(path), batch); }
  Policy(Policy&&) = default;  // the layers point into the file's arrays, which a move keeps in place
  Policy(const Policy&) = delete;
  Policy& operator=(const Policy&) = delete;

  // Starts new episodes for `batch` rows (0 keeps the current count).
  void Reset(int batch = 0);
  // obs [batch, obs_dim] raw observations; reward [batch]: the reward each row got for its previous
  // action (ignored on the first call after Reset; null = 0); action [batch, act_dim] out.
  void Act(const float* obs, const double* reward, float* action);

  int batch() const { return B_; }
  int obs_dim() const { return f_.obs_dim; }
  int act_dim() const { return f_.act_dim; }
  int steps() const { return t_; }  // Act calls since Reset
  // The return-to-go the next episodes start from, in the environment's units (default: the run's).
  void set_target_return(double target) { f_.target_return = target; }
  // The file's header fields and arrays; the linear layers' weights have moved into the policy.
  const PolicyFile& file() const { return f_; }

 private:
  struct Linear {                     // y = x W^T + b with W's kept rows and columns (policy_file.h)
    std::vector<int32_t> rows, cols;  // kept indices (empty = all)
    int kr = 0, kc = 0;               // kept rows and columns
    PackedWeight w;                   // the kept block [kr, kc], laid out for the product (gemm.h)
    const float* b = nullptr;
  };
  struct Layer {
    const float *ln1_w, *ln1_b, *ln2_w, *ln2_b;
    Linear attn, proj, fc, fc2;
    std::vector<PackedWeight> pk, pv;  // per head: the prompt's keys [Tp, hd] and values^T [hd, Tp]
  };
  void Forward(int L, float* action);
  void Apply(const Linear& l, const float* x, int n, int in, int out, float* y);
  void QKV(const Layer& ly, int rows, int Tm, bool last);
  // base: one row's [Tm, 3D] queries, keys and values.
  void Attend(const Layer& ly, const float* base, int Tm, bool last, float* y);
  // Moves weight `w` (its values then leave the file's array) into the transposed layout.
  static Linear MakeLinear(Array& w, const float* b);

  PolicyFile f_;
  int B_ = 0, t_ = 0, D_ = 0, H_ = 0, hd_ = 0, Tp_ = 0;
  std::vector<Layer> layers_;
  Linear state_, action_, head_;
  const float *w_return_, *b_return_, *time_, *eln_w_, *eln_b_, *lnf_w_, *lnf_b_;
  const float* task_row_ = nullptr;  // MTDT task embedding [task_embed_dim]
  std::vector<float> key_valid_;     // [Tp]: 1 for valid prompt tokens
  std::vector<float> s_, a_, r_;     // the window: [B, K, S] [B, K, A] [B, K]
  std::vector<int> tau_;             // [K] timesteps of the window's steps
  int L_ = 0;                        // steps in the window
  int cached_ = 0;                   // leading steps of the window whose kv0_ rows are complete
  std::vector<float> kv0_;           // [B, 3K - 1, 3D]: the first block's qkv of the window's tokens
  std::vector<float> x_, h_, qkv_, y_, m_, sm_, gather_, tmp_, sin_, as_, se_, ae_, ln_;  // work buffers
  PackedWeight kpack_, vpack_;  // one head's main keys [Tm, hd] and values^T [hd, Tm], packed per call
};

}  // namespace harmodt::infer
