// Shadowless internal: a small thread team with a barrier (not installed).
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace shadowless
{
namespace detail
{
inline int resolveThreads(int requested)
{
  if (requested > 0)
  {
    return std::min(requested, 256);
  }
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(std::min(hw, 256u));
}

class Barrier
{
public:
  explicit Barrier(int count)
    : Count(count)
  {
  }
  void wait()
  {
    std::unique_lock<std::mutex> lock(this->Mutex);
    const std::size_t gen = this->Generation;
    if (++this->Arrived == this->Count)
    {
      this->Arrived = 0;
      ++this->Generation;
      this->Cv.notify_all();
      return;
    }
    this->Cv.wait(lock, [&] { return gen != this->Generation; });
  }

private:
  std::mutex Mutex;
  std::condition_variable Cv;
  int Count;
  int Arrived = 0;
  std::size_t Generation = 0;
};

/// Run fn(thread, threads) on `threads` threads (the caller is thread 0) and rethrow
/// the first exception any of them threw.
inline void runTeam(int threads, const std::function<void(int, int)>& fn)
{
  std::exception_ptr error;
  std::mutex errorMutex;
  auto guarded = [&](int t)
  {
    try
    {
      fn(t, threads);
    }
    catch (...)
    {
      std::lock_guard<std::mutex> lock(errorMutex);
      if (!error)
      {
        error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t)
  {
    pool.emplace_back(guarded, t);
  }
  guarded(0);
  for (auto& th : pool)
  {
    th.join();
  }
  if (error)
  {
    std::rethrow_exception(error);
  }
}

/// Dynamic loop over [0, n) in chunks of `grain`; f(begin, end) per chunk. Results must
/// not depend on which thread runs a chunk.
inline void parallelFor(int threads, std::size_t n, std::size_t grain,
  const std::function<void(std::size_t, std::size_t)>& f)
{
  if (n == 0)
  {
    return;
  }
  grain = std::max<std::size_t>(grain, 1);
  threads = static_cast<int>(std::min<std::size_t>(threads, (n + grain - 1) / grain));
  if (threads <= 1)
  {
    f(0, n);
    return;
  }
  std::atomic<std::size_t> next{ 0 };
  runTeam(threads,
    [&](int, int)
    {
      for (;;)
      {
        const std::size_t b = next.fetch_add(grain);
        if (b >= n)
        {
          return;
        }
        f(b, std::min(n, b + grain));
      }
    });
}

/// Contiguous, ordered partition of [0, n) into `parts` ranges.
inline std::pair<std::size_t, std::size_t> partition(std::size_t n, int part, int parts)
{
  const std::size_t b = n * part / parts;
  const std::size_t e = n * (part + 1) / parts;
  return { b, e };
}
} // namespace detail
} // namespace shadowless
