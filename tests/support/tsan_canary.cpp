// Built in the ThreadSanitizer build only: two parallel bodies that write one variable without
// synchronisation. Its ctest entry passes when ThreadSanitizer reports the race, which shows
// that the suppressions in tsan.supp and the edges of parallel.hpp leave races between bodies
// visible.
#include <cstdio>

#include "common/parallel.hpp"

int main() {
  long shared = 0;
  spinvar::detail::parallel_for(0, 2000, [&](int i) {
    for (int k = 0; k < 2000; ++k)
      shared += i + k;  // the race (long enough for both threads to join)
  });
  std::printf("%ld\n", shared);
  return 0;
}
