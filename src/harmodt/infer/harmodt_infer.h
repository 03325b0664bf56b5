/* harmodt_infer's C API: load an exported policy (.hdtp, `harmodt export`) and act with it, without
 * LibTorch. Every function that can fail returns 0 on success and -1 on failure; the message is
 * then in hdtp_last_error (per policy; hdtp_load writes its message into `err`).
 *
 *   char err[512];
 *   hdtp_policy* p = hdtp_load("policy.hdtp", 1, err, sizeof err);
 *   if (!p) { fprintf(stderr, "%s\n", err); return 2; }
 *   float obs[...], act[...]; double reward = 0;
 *   hdtp_reset(p, 0);
 *   hdtp_act(p, obs, &reward, act);  // reward: of the previous action (ignored after a reset)
 *   hdtp_free(p);
 */
#ifndef HARMODT_INFER_H_
#define HARMODT_INFER_H_
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hdtp_policy hdtp_policy;

/* Loads `path` for `batch` rows stepping together; NULL on failure with the reason in err. */
hdtp_policy* hdtp_load(const char* path, int batch, char* err, size_t err_len);
void hdtp_free(hdtp_policy* p);
int hdtp_obs_dim(const hdtp_policy* p);
int hdtp_act_dim(const hdtp_policy* p);
int hdtp_batch(const hdtp_policy* p);
/* Starts new episodes (batch 0 keeps the current count). */
int hdtp_reset(hdtp_policy* p, int batch);
/* obs [batch, obs_dim] raw observations; reward [batch] of the previous actions (NULL = 0);
 * action [batch, act_dim] out. */
int hdtp_act(hdtp_policy* p, const float* obs, const double* reward, float* action);
int hdtp_set_target_return(hdtp_policy* p, double target);
const char* hdtp_last_error(const hdtp_policy* p);
/* Sets the process's BLAS threads (OpenBLAS; returns -1 with another BLAS). 1 suits one action. */
int hdtp_set_blas_threads(int threads);

#ifdef __cplusplus
}
#endif
#endif /* HARMODT_INFER_H_ */
