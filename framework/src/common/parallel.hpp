#pragma once
// TBB's parallel loops with the happens-before edges ThreadSanitizer cannot see. Debian's oneTBB
// is not built with -fsanitize=thread, so the hand-off of work to its threads and back is
// invisible to it; these edges state what TBB guarantees: what the caller did before handing
// work over happens before each body, and each body before what follows the parallel call.
// Outside a ThreadSanitizer build every function here is the TBB call alone.
//
// The fork and join edges are at fixed addresses: a body's first act is to take the fork edge,
// before it reads anything TBB handed it (its own captures included). Bodies never take the
// join edge, so two bodies racing with each other are still reported.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <type_traits>

#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#endif

namespace spinvar::detail {

inline void happens_before(const void* edge) {
#if defined(__SANITIZE_THREAD__)
  __tsan_release(const_cast<void*>(edge));
#else
  (void)edge;
#endif
}

inline void happens_after(const void* edge) {
#if defined(__SANITIZE_THREAD__)
  __tsan_acquire(const_cast<void*>(edge));
#else
  (void)edge;
#endif
}

inline char fork_edge = 0, join_edge = 0;

// The caller, once everything its bodies read is in place.
inline void fork() { happens_before(&fork_edge); }
// The caller, after the parallel call returned.
inline void joined() { happens_after(&join_edge); }

// A scope guard for a body: entered after the fork, left before the join.
class InsideFork {
 public:
  InsideFork() { happens_after(&fork_edge); }
  ~InsideFork() { happens_before(&join_edge); }
  InsideFork(const InsideFork&) = delete;
  InsideFork& operator=(const InsideFork&) = delete;
};

// A serial stage's body (TBB runs them one at a time, in turn): each run happens after the one
// before it.
class InTurn {
 public:
  explicit InTurn(const void* edge) : edge_(edge) { happens_after(edge_); }
  ~InTurn() { happens_before(edge_); }
  InTurn(const InTurn&) = delete;
  InTurn& operator=(const InTurn&) = delete;

 private:
  const void* edge_;
};

// The body TBB copies into its tasks: each copy forks, so what a task reads of it was written
// before the edge the task takes first.
template <class Index, class Body>
class ForkedBody {
 public:
  explicit ForkedBody(const Body& body) : body_(&body) {}
  // A worker splitting its range copies its own body: it takes the fork edge before reading it.
  ForkedBody(const ForkedBody& other) : body_(read(other)) { fork(); }
  ForkedBody& operator=(const ForkedBody&) = delete;
  void operator()(const tbb::blocked_range<Index>& r) const {
    const InsideFork inside;
    if constexpr (std::is_invocable_v<const Body&, Index, Index>)
      (*body_)(r.begin(), r.end());
    else
      for (Index i = r.begin(); i != r.end(); ++i) (*body_)(i);
  }

 private:
  static const Body* read(const ForkedBody& other) {
    happens_after(&fork_edge);
    return other.body_;
  }
  const Body* body_;
};

// body(i) for each i in [first, last), or body(begin, end) for each of the subranges TBB splits
// it into (for a body that sets up scratch space once per subrange).
template <class Index, class Body>
void parallel_for(Index first, Index last, const Body& body) {
  if (first >= last) return;
  fork();
  tbb::parallel_for(tbb::blocked_range<Index>(first, last), ForkedBody<Index, Body>(body));
  joined();
}

}  // namespace spinvar::detail
