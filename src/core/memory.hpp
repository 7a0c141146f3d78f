// The allocator's free memory back to the system. glibc keeps the pages of freed blocks in the process (it raises its
// mmap threshold to the largest block freed so far, so later temporaries come from the heap and stay there when
// freed): a 2e5-particle suspension held 0.1 KB per particle more than it used while stepping. Called where a run
// has just freed its temporaries (before its first step, after a checkpoint); a few hundred microseconds each.
#pragma once
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace sedem {

inline void release_free_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace sedem
