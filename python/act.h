// Policy.act for both halves of the Python package (module.cc: harmodt_infer's policy; nn_module.cc:
// eval::Policy): the numpy shape checks, the rewards, and one Act call without the GIL.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <vector>

#include "harmodt/core/error.h"

namespace harmodt::python {

using FloatArray = pybind11::array_t<float, pybind11::array::c_style | pybind11::array::forcecast>;
using DoubleArray = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;

// obs [S] (batch 1) or [B, S]; reward: None, a number or B numbers (of the previous actions).
template <class P>
FloatArray Act(P& p, const FloatArray& obs, const pybind11::object& reward) {
  const int B = p.batch(), S = p.obs_dim(), A = p.act_dim();
  const bool single = obs.ndim() == 1;
  HARMODT_REQUIRE(
      (single && B == 1 && obs.shape(0) == S) || (obs.ndim() == 2 && obs.shape(0) == B && obs.shape(1) == S),
      "obs: expected shape ({},) or ({}, {}) for batch {}, got {} dims", S, B, S, B, obs.ndim());
  std::vector<double> rew(B, 0.0);
  if (!reward.is_none()) {
    const DoubleArray r = DoubleArray::ensure(reward);
    HARMODT_REQUIRE(r && r.size() == B, "reward: expected {} values (one per row), got {}", B,
                    r ? r.size() : 0);
    std::copy_n(r.data(), B, rew.begin());
  }
  FloatArray out = single ? FloatArray(A) : FloatArray(std::vector<pybind11::ssize_t>{B, A});
  pybind11::gil_scoped_release nogil;
  p.Act(obs.data(), rew.data(), out.mutable_data());
  return out;
}

}  // namespace harmodt::python
