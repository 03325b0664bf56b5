// harmodt_infer's forward without LibTorch: the packed Model, a task's Conditioning and the Policy
// (policy.h).
#include "harmodt/infer/policy.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "harmodt/core/simd.h"

extern "C" void openblas_set_num_threads(int) __attribute__((weak));

namespace harmodt::infer {

bool SetBlasThreads(int threads) {
  if (!openblas_set_num_threads) return false;
  openblas_set_num_threads(threads);
  return true;
}

namespace {

constexpr float kEps = 1e-5f;  // the model's LayerNorm epsilon

std::string Shape(const std::vector<int64_t>& s) {
  std::string o = "[";
  for (size_t i = 0; i < s.size(); ++i) o += (i ? ", " : "") + std::to_string(s[i]);
  return o + "]";
}

// The array `name` with shape `shape`; Error naming it otherwise.
const Array& Need(const PolicyFile& f, const std::string& name, const std::vector<int64_t>& shape) {
  const Array& a = f.Get(name);
  if (a.shape != shape)
    throw Error("policy file array '" + name + "' has shape " + Shape(a.shape) + ", the model needs " +
                Shape(shape));
  return a;
}

// The hot loops, built for AVX-512, AVX2 and the baseline (core/simd.h; -ffp-contract=off keeps
// every version's rounding). Sums over a row run in 16 lanes, so they vectorise.
HARMODT_CLONES float Sum16(const float* x, int n) {
  float acc[16] = {0};
  int d = 0;
  for (; d + 16 <= n; d += 16)
    for (int k = 0; k < 16; ++k) acc[k] += x[d + k];
  float s = 0;
  for (; d < n; ++d) s += x[d];
  for (int k = 0; k < 16; ++k) s += acc[k];
  return s;
}

// y = LayerNorm(x) over rows of D; `c` is scratch of D floats.
HARMODT_CLONES void LayerNorm(const float* x, int n, int D, const float* w, const float* b, float* y,
                              float* c) {
  for (int i = 0; i < n; ++i, x += D, y += D) {
    const float mean = Sum16(x, D) / D;
    for (int d = 0; d < D; ++d) c[d] = (x[d] - mean) * (x[d] - mean);
    const float rstd = 1.0f / std::sqrt(Sum16(c, D) / D + kEps);
    for (int d = 0; d < D; ++d) y[d] = (x[d] - mean) * rstd * w[d] + b[d];
  }
}

}  // namespace

Model::Model(PolicyFile file) : f_(std::move(file)) {
  const PolicyFile& f = f_;
  if (f.layers < 1 || f.heads < 1 || f.embed < 1 || f.embed % f.heads != 0 || f.context < 1 ||
      f.max_ep_len < 1 || f.obs_dim < 1 || f.act_dim < 1 || f.task_embed_dim < 0 || f.prompt_tokens < 0 ||
      !(f.return_scale > 0))
    throw Error("policy file '" + f.source + "' has an invalid model shape");
  if (f.activation != "relu" && f.activation != "gelu")
    throw Error("policy file: unknown activation '" + f.activation + "' (relu or gelu)");
  D_ = f.embed, H_ = f.heads, hd_ = D_ / H_, Tp_ = f.prompt_tokens;
  const int64_t D = D_, S = f.obs_dim, A = f.act_dim;
  auto lin = [&](const std::string& n, int64_t out, int64_t in) {
    Need(f, n + ".weight", {out, in});
    return MakeLinear(f_.arrays.at(n + ".weight"), Need(f, n + ".bias", {out}).data.data());
  };
  auto vec = [&](const std::string& n, int64_t size) { return Need(f, n, {size}).data.data(); };
  state_ = lin("embed_state", D, S + f.task_embed_dim);
  action_ = lin("embed_action", D, A);
  head_ = lin("predict_action", A, D);
  w_return_ = Need(f, "embed_return.weight", {D, 1}).data.data(), b_return_ = vec("embed_return.bias", D);
  time_ = Need(f, "embed_timestep.weight", {f.max_ep_len, D}).data.data();
  eln_w_ = vec("embed_ln.weight", D), eln_b_ = vec("embed_ln.bias", D);
  lnf_w_ = vec("ln_f.weight", D), lnf_b_ = vec("ln_f.bias", D);
  for (int l = 0; l < f.layers; ++l) {
    const std::string p = "h" + std::to_string(l) + ".";
    Layer y{};
    y.ln1_w = vec(p + "ln1.weight", D), y.ln1_b = vec(p + "ln1.bias", D);
    y.ln2_w = vec(p + "ln2.weight", D), y.ln2_b = vec(p + "ln2.bias", D);
    y.attn = lin(p + "attn.c_attn", 3 * D, D), y.proj = lin(p + "attn.c_proj", D, D);
    y.fc = lin(p + "mlp.c_fc", 4 * D, D), y.fc2 = lin(p + "mlp.c_proj", D, 4 * D);
    layers_.push_back(std::move(y));
  }
}

Model::Linear Model::MakeLinear(Array& w, const float* b) {
  Linear l;
  l.rows = w.rows, l.cols = w.cols, l.b = b;
  l.kr = static_cast<int>(w.KeptRows()), l.kc = static_cast<int>(w.KeptCols());
  l.w = PackedWeight(w.data.data(), l.kr, l.kc);
  std::vector<float>().swap(w.data);
  return l;
}

Conditioning::Conditioning(const PolicyFile& f, const Model& m) {
  const PolicyFile& mf = m.file();
  if (f.layers != mf.layers || f.heads != mf.heads || f.embed != mf.embed ||
      f.prompt_tokens != mf.prompt_tokens || f.task_embed_dim != mf.task_embed_dim || f.obs_dim != mf.obs_dim)
    throw Error("policy file '" + f.source + "': the task's model shape differs from the policy's");
  if (!f.state_mean.empty() &&
      (f.state_mean.size() != size_t(f.obs_dim) || f.state_std.size() != f.state_mean.size()))
    throw Error("policy file '" + f.source + "': state_mean and state_std need obs_dim values");
  state_mean = f.state_mean, state_std = f.state_std;
  if (f.task_embed_dim > 0) task_row = Need(f, "task_embed", {f.task_embed_dim}).data;
  const int H = m.H_, Tp = m.Tp_, hd = m.hd_;
  if (Tp == 0) return;
  key_valid = Need(f, "prompt.key_valid", {Tp}).data;
  pk.resize(f.layers), pv.resize(f.layers);
  for (int l = 0; l < f.layers; ++l) {  // packed per head
    const Array& k = Need(f, "prompt.k." + std::to_string(l), {H, Tp, hd});
    const Array& v = Need(f, "prompt.v." + std::to_string(l), {H, Tp, hd});
    for (int h = 0; h < H; ++h) {
      const size_t off = size_t(h) * Tp * hd;
      pk[l].emplace_back(k.data.data() + off, Tp, hd);
      pv[l].emplace_back().Pack(v.data.data() + off, hd, hd, Tp, Source::kInByOut);
    }
  }
}

Policy::Policy(PolicyFile file, int batch) : m_(std::make_shared<const Model>(std::move(file))) {
  conds_.push_back(std::make_shared<const Conditioning>(m_->file(), *m_));
  target_ = f().target_return;
  Reset(batch);
}

Policy::Policy(std::shared_ptr<const Model> model, std::vector<std::shared_ptr<const Conditioning>> rows)
    : m_(std::move(model)), conds_(std::move(rows)) {
  if (!m_ || conds_.empty()) throw Error("Policy: needs a model and at least one row");
  for (const auto& c : conds_)
    if (!c) throw Error("Policy: a row without a conditioning");
  target_ = f().target_return;
  Reset(static_cast<int>(conds_.size()));
}

void Policy::Reset(int batch) {
  if (batch < 0) throw Error("Policy::Reset: batch must be >= 0 (got " + std::to_string(batch) + ")");
  if (batch > 0 && conds_.size() > 1 && batch != static_cast<int>(conds_.size()))
    throw Error("Policy::Reset: rows of several tasks keep their count (" + std::to_string(conds_.size()) +
                ")");
  if (batch > 0) B_ = batch;
  if (B_ < 1) throw Error("Policy: batch must be >= 1");
  const int K = f().context;
  s_.assign(size_t(B_) * K * f().obs_dim, 0.0f);
  a_.assign(size_t(B_) * K * f().act_dim, 0.0f);
  r_.assign(size_t(B_) * K, 0.0f);
  tau_.assign(K, 0);
  t_ = 0, L_ = 0, cached_ = 0;
  kv0_.assign(size_t(B_) * (3 * K - 1) * 3 * m_->D_, 0.0f);
}

void Policy::Act(const float* obs, const double* reward, float* action) {
  const PolicyFile& f = this->f();
  const int K = f.context, S = f.obs_dim, A = f.act_dim;
  if (L_ == K) {  // slide the window by one step
    for (int b = 0; b < B_; ++b) {
      std::memmove(&s_[size_t(b) * K * S], &s_[(size_t(b) * K + 1) * S], sizeof(float) * (K - 1) * S);
      std::memmove(&a_[size_t(b) * K * A], &a_[(size_t(b) * K + 1) * A], sizeof(float) * (K - 1) * A);
      std::memmove(&r_[size_t(b) * K], &r_[size_t(b) * K + 1], sizeof(float) * (K - 1));
    }
    std::memmove(tau_.data(), tau_.data() + 1, sizeof(int) * (K - 1));
    const size_t rows = 3 * K - 1, ld = 3 * size_t(m_->D_);  // the first block's cached tokens shift too
    for (int b = 0; b < B_; ++b)
      std::memmove(&kv0_[b * rows * ld], &kv0_[(b * rows + 3) * ld], sizeof(float) * (rows - 3) * ld);
    cached_ = std::max(cached_ - 1, 0);
    --L_;
  }
  const int k = L_++;
  tau_[k] = std::min(t_, f.max_ep_len - 1);
  for (int b = 0; b < B_; ++b) {
    float* s = &s_[(size_t(b) * K + k) * S];
    const float* o = obs + size_t(b) * S;
    const Conditioning& c = row(b);
    for (int d = 0; d < S; ++d)
      s[d] = c.state_mean.empty() ? o[d] : (o[d] - c.state_mean[d]) / c.state_std[d];
    float& r = r_[size_t(b) * K + k];
    if (t_ == 0)
      r = static_cast<float>(target_ / f.return_scale);
    else  // the RTG falls by the previous step's reward / scale
      r = static_cast<float>(r_[size_t(b) * K + k - 1] - (reward ? reward[b] : 0.0) / f.return_scale);
    std::fill_n(&a_[(size_t(b) * K + k) * A], A, 0.0f);  // a_t is not known yet (never attended to)
  }
  Forward(L_, action);
  for (int b = 0; b < B_; ++b) std::copy_n(action + size_t(b) * A, A, &a_[(size_t(b) * K + k) * A]);
  ++t_;
}

void Policy::Apply(const Linear& l, const float* x, int n, int in, int out, float* y) {
  for (int i = 0; i < n; ++i) std::copy_n(l.b, out, y + size_t(i) * out);
  if (l.rows.empty() && l.cols.empty()) return l.w.Multiply(n, x, in, true, y, out);  // y += x W^T
  const int kr = l.kr, kc = l.kc;
  const float* xc = x;
  if (!l.cols.empty()) {  // gather the kept input columns
    gather_.resize(size_t(n) * kc);
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < kc; ++c) gather_[size_t(i) * kc + c] = x[size_t(i) * in + l.cols[c]];
    xc = gather_.data();
  }
  tmp_.resize(size_t(n) * kr);
  l.w.Multiply(n, xc, kc, false, tmp_.data(), kr);
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < kr; ++r)
      y[size_t(i) * out + (l.rows.empty() ? r : l.rows[r])] += tmp_[size_t(i) * kr + r];
}

// softmax(q k^T / sqrt(hd)) v for one row's queries (all Tm, or only the last), over the valid prompt
// keys and the causal main keys, per head: scores and outputs by the packed kernel (gemm.h), the
// softmax in a loop; y [Tq, D].
void Policy::Attend(size_t l, const Conditioning& c, const float* base, int Tm, bool last, float* y) {
  const int D = m_->D_, hd = m_->hd_, ld = 3 * D, Tp = m_->Tp_;
  const int first = last ? Tm - 1 : 0, Tq = Tm - first;
  const float scale = static_cast<float>(1.0 / std::sqrt(static_cast<double>(hd)));
  std::vector<float>& sp = m_buf_;  // [Tq, Tp] prompt scores, then probabilities
  std::vector<float>& sm = sm_;     // [Tq, Tm] main scores, then probabilities (0 above the diagonal)
  sp.resize(size_t(Tq) * std::max(Tp, 1));
  sm.resize(size_t(Tq) * Tm);
  for (int h = 0; h < m_->H_; ++h) {
    const float* q = base + size_t(first) * ld + h * hd;               // [Tq, hd], row stride 3D
    kpack_.Pack(base + D + h * hd, ld, Tm, hd, Source::kOutByIn);      // keys [Tm, hd]
    vpack_.Pack(base + 2 * D + h * hd, ld, hd, Tm, Source::kInByOut);  // values [Tm, hd] = (V^T)^T
    if (Tp > 0) c.pk[l][h].Multiply(Tq, q, ld, false, sp.data(), Tp);
    kpack_.Multiply(Tq, q, ld, false, sm.data(), Tm);
    for (int r = 0; r < Tq; ++r) {
      const int i = first + r;  // the query's position: keys 0..i of the main sequence
      float* pp = sp.data() + size_t(r) * Tp;
      float* pm = sm.data() + size_t(r) * Tm;
      float mx = -INFINITY;
      for (int j = 0; j < Tp; ++j)
        if (c.key_valid[j] != 0) mx = std::max(mx, pp[j] *= scale);
      for (int j = 0; j <= i; ++j) mx = std::max(mx, pm[j] *= scale);
      double sum = 0;
      for (int j = 0; j < Tp; ++j) sum += (pp[j] = c.key_valid[j] != 0 ? std::exp(pp[j] - mx) : 0.0f);
      for (int j = 0; j <= i; ++j) sum += (pm[j] = std::exp(pm[j] - mx));
      const float inv = static_cast<float>(1.0 / sum);
      for (int j = 0; j < Tp; ++j) pp[j] *= inv;
      for (int j = 0; j <= i; ++j) pm[j] *= inv;
      std::fill(pm + i + 1, pm + Tm, 0.0f);
    }
    float* out = y + h * hd;  // [Tq, hd], row stride D
    vpack_.Multiply(Tq, sm.data(), Tm, false, out, D);
    if (Tp > 0) c.pv[l][h].Multiply(Tq, sp.data(), Tp, true, out, D);
  }
}

// qkv_ [rows, 3D] = the block's query, key and value projection of h_. In the last block only each
// row's last query is used, so only those are computed.
void Policy::QKV(const Layer& ly, int rows, int Tm, bool last) {
  const int D = m_->D_;
  qkv_.resize(size_t(rows) * 3 * D);
  if (last && ly.attn.rows.empty() && ly.attn.cols.empty() && D % 32 == 0) {
    for (int i = 0; i < rows; ++i) std::copy_n(ly.attn.b, 3 * D, &qkv_[size_t(i) * 3 * D]);
    ly.attn.w.Multiply(rows, h_.data(), D, true, qkv_.data(), 3 * D, D, 3 * D);
    ly.attn.w.Multiply(B_, &h_[size_t(Tm - 1) * D], Tm * D, true, &qkv_[size_t(Tm - 1) * 3 * D], Tm * 3 * D,
                       0, D);
  } else {
    Apply(ly.attn, h_.data(), rows, D, 3 * D, qkv_.data());
  }
}

void Policy::Forward(int L, float* action) {
  const Model& m = *m_;
  const PolicyFile& f = m.f_;
  const int K = f.context, S = f.obs_dim, A = f.act_dim, D = m.D_, dz = f.task_embed_dim;
  const int Tm = 3 * L - 1, N = B_ * L;
  ln_.resize(D);
  // Embeddings of the window's steps: r, s, a tokens each plus the timestep's row, then LayerNorm.
  sin_.resize(size_t(N) * (S + dz));
  std::vector<float>& as = as_;  // [N, A]
  as.resize(size_t(N) * A);
  for (int b = 0; b < B_; ++b)
    for (int k = 0; k < L; ++k) {
      float* si = &sin_[(size_t(b) * L + k) * (S + dz)];
      std::copy_n(&s_[(size_t(b) * K + k) * S], S, si);
      if (dz > 0) std::copy_n(row(b).task_row.data(), dz, si + S);
      std::copy_n(&a_[(size_t(b) * K + k) * A], A, &as[(size_t(b) * L + k) * A]);
    }
  std::vector<float>&se = se_, &ae = ae_;  // [N, D] state and action embeddings
  se.resize(size_t(N) * D), ae.resize(size_t(N) * D);
  Apply(m.state_, sin_.data(), N, S + dz, D, se.data());
  Apply(m.action_, as.data(), N, A, D, ae.data());
  x_.resize(size_t(B_) * Tm * D);
  for (int b = 0; b < B_; ++b)
    for (int k = 0; k < L; ++k) {
      const float* time = m.time_ + size_t(tau_[k]) * D;
      const float rtg = f.return_conditioning ? r_[size_t(b) * K + k] : 0.0f;
      float* xr = &x_[(size_t(b) * Tm + 3 * k) * D];
      const size_t e = (size_t(b) * L + k) * D;
      for (int d = 0; d < D; ++d) {
        xr[d] = rtg * m.w_return_[d] + m.b_return_[d] + time[d];
        xr[D + d] = se[e + d] + time[d];
        if (k + 1 < L) xr[2 * D + d] = ae[e + d] + time[d];  // the last action token is dropped
      }
    }
  LayerNorm(x_.data(), B_ * Tm, D, m.eln_w_, m.eln_b_, x_.data(), ln_.data());

  int rows = B_ * Tm;  // rows of x_: every token, then only each row's last state token
  for (size_t l = 0; l < m.layers_.size(); ++l) {
    const Layer& ly = m.layers_[l];
    const bool last = l + 1 == m.layers_.size();
    h_.resize(size_t(rows) * D);
    const int Tq = last ? 1 : Tm;
    y_.resize(size_t(B_) * Tq * D);
    if (l == 0 && !last) {
      // The first block's queries, keys and values depend on their own token only (its embedding),
      // so they are kept across calls: only the tokens from the first step not complete in the
      // previous call are computed (the previous step's action token has just become known).
      const int from = 3 * cached_, fresh = Tm - from, Kt = 3 * K - 1;
      for (int b = 0; b < B_; ++b) {
        float* kv = &kv0_[(size_t(b) * Kt + from) * 3 * D];
        LayerNorm(&x_[(size_t(b) * Tm + from) * D], fresh, D, ly.ln1_w, ly.ln1_b, h_.data(), ln_.data());
        Apply(ly.attn, h_.data(), fresh, D, 3 * D, kv);
        Attend(l, row(b), &kv0_[size_t(b) * Kt * 3 * D], Tm, false, &y_[size_t(b) * Tm * D]);
      }
      cached_ = L - 1;  // the last step's action token is not part of this call
    } else {
      LayerNorm(x_.data(), rows, D, ly.ln1_w, ly.ln1_b, h_.data(), ln_.data());
      QKV(ly, rows, Tm, last);
      for (int b = 0; b < B_; ++b)
        Attend(l, row(b), &qkv_[size_t(b) * Tm * 3 * D], Tm, last, &y_[size_t(b) * Tq * D]);
    }
    if (last) {  // keep each row's last token
      for (int b = 0; b < B_; ++b)
        std::memmove(&x_[size_t(b) * D], &x_[(size_t(b) * Tm + Tm - 1) * D], sizeof(float) * D);
      rows = B_;
    }
    h_.resize(size_t(rows) * D);
    Apply(ly.proj, y_.data(), rows, D, D, h_.data());
    for (size_t i = 0; i < size_t(rows) * D; ++i) x_[i] += h_[i];
    LayerNorm(x_.data(), rows, D, ly.ln2_w, ly.ln2_b, h_.data(), ln_.data());
    std::vector<float>& u = qkv_;  // [rows, 4D], reusing the qkv buffer
    u.resize(size_t(rows) * 4 * D);
    Apply(ly.fc, h_.data(), rows, D, 4 * D, u.data());
    if (f.activation == "gelu")
      for (float& v : u) v = 0.5f * v * (1.0f + std::erf(v * static_cast<float>(M_SQRT1_2)));
    else
      for (float& v : u) v = v > 0 ? v : 0.0f;
    Apply(ly.fc2, u.data(), rows, 4 * D, D, h_.data());
    for (size_t i = 0; i < size_t(rows) * D; ++i) x_[i] += h_[i];
  }
  h_.resize(size_t(B_) * D);
  LayerNorm(x_.data(), B_, D, m.lnf_w_, m.lnf_b_, h_.data(), ln_.data());
  Apply(m.head_, h_.data(), B_, D, A, action);
  for (int i = 0; i < B_ * A; ++i) action[i] = std::tanh(action[i]);
}

}  // namespace harmodt::infer
