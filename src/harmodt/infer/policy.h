// harmodt_infer: an exported policy (.hdtp, policy_file.h) acting without LibTorch. The same
// forward as PromptDTImpl::ActLast (model/prompt_dt.h) with the prompt's keys and values read from
// the file: float32; every product (linear layers, attention scores and outputs) on the packed kernel
// of gemm.h, the softmax and LayerNorm in plain loops. Work that does not change between calls is not
// redone: the first block's queries, keys and values of the window's tokens are kept (each depends on
// its own token only), and the last block computes only the last token's query.
//
// Three parts: a Model (the body's weights, packed once), a Conditioning per task (its prompt's keys
// and values, state statistics and MTDT task row) and the Policy (the episodes' windows). The
// evaluator's packed engine (eval/evaluator.h) shares one Model between the tasks of a mask group and
// gives each row its task's Conditioning; a file's policy has one of each.
//
// Stateful, like the evaluator: Reset starts `batch` episodes, and each Act call takes the rows' raw
// observations and the rewards of their previous actions and returns their next actions. The policy
// keeps the last K steps (normalised states, actions, returns-to-go starting at target / scale and
// falling by reward / scale, timesteps). All rows step together.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "harmodt/infer/gemm.h"
#include "harmodt/infer/policy_file.h"

namespace harmodt::infer {

// Sets the BLAS threads of the process (OpenBLAS's openblas_set_num_threads; a no-op with another
// BLAS). One action is too small to split: with the OpenMP default, two threads on a busy machine
// made a 500-step episode 16x slower (docs/export.md). Returns false when the BLAS has no such call.
bool SetBlasThreads(int threads);

class Policy;

// The weights of a policy file laid out for the products (gemm.h): the embeddings, the blocks and
// the head. Const once made, so policies on several threads may act with one Model.
class Model {
 public:
  // Error when the file's arrays do not fit its model. The linear layers' weights move into the
  // packed layout (their arrays in file() are then empty); the task's arrays stay (Conditioning).
  explicit Model(PolicyFile file);
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;
  const PolicyFile& file() const { return f_; }

 private:
  friend class Policy;
  friend struct Conditioning;
  struct Linear {                     // y = x W^T + b with W's kept rows and columns (policy_file.h)
    std::vector<int32_t> rows, cols;  // kept indices (empty = all)
    int kr = 0, kc = 0;               // kept rows and columns
    PackedWeight w;                   // the kept block [kr, kc], laid out for the product (gemm.h)
    const float* b = nullptr;
  };
  struct Layer {
    const float *ln1_w, *ln1_b, *ln2_w, *ln2_b;
    Linear attn, proj, fc, fc2;
  };
  // Moves weight `w` (its values then leave the file's array) into the packed layout.
  static Linear MakeLinear(Array& w, const float* b);

  PolicyFile f_;
  int D_ = 0, H_ = 0, hd_ = 0, Tp_ = 0;
  std::vector<Layer> layers_;
  Linear state_, action_, head_;
  const float *w_return_, *b_return_, *time_, *eln_w_, *eln_b_, *lnf_w_, *lnf_b_;
};

// One task's conditioning for a Model: read from a policy file's task arrays (prompt.k.L,
// prompt.v.L, prompt.key_valid, task_embed) and header (state_mean, state_std).
struct Conditioning {
  // Error when `f`'s arrays do not fit `m`'s shape.
  Conditioning(const PolicyFile& f, const Model& m);
  std::vector<std::vector<PackedWeight>> pk, pv;  // [layer][head]: keys [Tp, hd], values^T [hd, Tp]
  std::vector<float> key_valid;                   // [Tp]: 1 for valid prompt tokens
  std::vector<float> state_mean, state_std;       // empty = no normalisation
  std::vector<float> task_row;                    // MTDT task embedding [task_embed_dim]
};

class Policy {
 public:
  explicit Policy(PolicyFile file, int batch = 1);  // Error when the file's arrays do not fit its model
  static Policy Load(const std::string& path, int batch = 1) { return Policy(ReadPolicyFile(path), batch); }
  // rows.size() episodes acting with `model`, row i conditioned by rows[i] (the evaluator's rows of
  // several tasks in one mask group). The target return starts as the model file's.
  Policy(std::shared_ptr<const Model> model, std::vector<std::shared_ptr<const Conditioning>> rows);
  Policy(Policy&&) = default;
  Policy(const Policy&) = delete;
  Policy& operator=(const Policy&) = delete;

  // Starts new episodes for `batch` rows (0 keeps the current count; rows of several conditionings
  // keep their count).
  void Reset(int batch = 0);
  // obs [batch, obs_dim] raw observations; reward [batch]: the reward each row got for its previous
  // action (ignored on the first call after Reset; null = 0); action [batch, act_dim] out.
  void Act(const float* obs, const double* reward, float* action);

  int batch() const { return B_; }
  int obs_dim() const { return f().obs_dim; }
  int act_dim() const { return f().act_dim; }
  int steps() const { return t_; }  // Act calls since Reset
  // The return-to-go the next episodes start from, in the environment's units (default: the run's).
  void set_target_return(double target) { target_ = target; }
  // The file's header fields and arrays; the linear layers' weights have moved into the model.
  const PolicyFile& file() const { return m_->file(); }

 private:
  using Linear = Model::Linear;
  using Layer = Model::Layer;
  const PolicyFile& f() const { return m_->f_; }
  void Forward(int L, float* action);
  void Apply(const Linear& l, const float* x, int n, int in, int out, float* y);
  void QKV(const Layer& ly, int rows, int Tm, bool last);
  // base: one row's [Tm, 3D] queries, keys and values; layer l, conditioned by c.
  void Attend(size_t l, const Conditioning& c, const float* base, int Tm, bool last, float* y);

  std::shared_ptr<const Model> m_;
  std::vector<std::shared_ptr<const Conditioning>> conds_;  // one per row, or a single one for all
  int B_ = 0, t_ = 0;
  double target_ = 0;
  const Conditioning& row(int b) const { return *conds_[conds_.size() == 1 ? 0 : b]; }
  std::vector<float> s_, a_, r_;  // the window: [B, K, S] [B, K, A] [B, K]
  std::vector<int> tau_;          // [K] timesteps of the window's steps
  int L_ = 0;                     // steps in the window
  int cached_ = 0;                // leading steps of the window whose kv0_ rows are complete
  std::vector<float> kv0_;        // [B, 3K - 1, 3D]: the first block's qkv of the window's tokens
  std::vector<float> x_, h_, qkv_, y_, m_buf_, sm_, gather_, tmp_, sin_, as_, se_, ae_, ln_;  // work buffers
  PackedWeight kpack_, vpack_;  // one head's main keys [Tm, hd] and values^T [hd, Tm], packed per call
};

}  // namespace harmodt::infer
