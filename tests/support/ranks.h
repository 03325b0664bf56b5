// Test helper: W ranks of one job as threads of this process, joined in one c10d Gloo group on a
// free loopback port (dist::Group), each running f(rank, group). An exception on a rank fails the test.
#pragma once
#include <gtest/gtest.h>

#include <chrono>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "harmodt/dist/group.h"
#include "harmodt/dist/launch.h"

namespace harmodt::testing {

inline void OnRanks(int W, const std::function<void(int, dist::Group&)>& f) {
  const int port = dist::FreePort();
  std::vector<std::thread> threads;
  std::mutex mu;
  std::vector<std::string> errors;
  for (int r = 0; r < W; ++r) {
    threads.emplace_back([&, r] {
      try {
        dist::Env e;
        e.rank = r, e.world = W, e.master_port = port;
        e.timeout = std::chrono::seconds(60);
        dist::Group g(e);
        f(r, g);
      } catch (const std::exception& ex) {
        std::lock_guard<std::mutex> lock(mu);
        errors.push_back("rank " + std::to_string(r) + ": " + ex.what());
      }
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& e : errors) ADD_FAILURE() << e;
}

}  // namespace harmodt::testing
