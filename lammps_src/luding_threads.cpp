/* ----------------------------------------------------------------------
   mesocontact: threads on the process's OpenMP runtime (luding_threads.h)

   The only file compiled with OpenMP (CMakeLists.txt: LUDING_OPENMP).  The
   runtime entry points the compiler calls for the directives below are
   declared weak: the plugin neither links a runtime nor fails to load
   without one; threads_available() tells whether the process has one.
------------------------------------------------------------------------- */

#include "luding_threads.h"

#include <algorithm>

#if defined(_OPENMP)
#include <omp.h>
// What GCC calls for "parallel" and "barrier" (libgomp's interface, which
// LLVM's libomp provides too), what Clang calls (libomp's), and the two
// queries below, all weak.  Set in the assembler: the compiler's own
// declarations of the GOMP_ entry points do not take #pragma weak.
__asm__(".weak GOMP_parallel\n"
        ".weak GOMP_barrier\n"
        ".weak __kmpc_fork_call\n"
        ".weak __kmpc_barrier\n"
        ".weak __kmpc_global_thread_num\n"
        ".weak __kmpc_push_num_threads\n"
        ".weak omp_get_thread_num\n"
        ".weak omp_get_num_threads\n");
#pragma weak omp_get_thread_num
#pragma weak omp_get_num_threads
#endif

namespace LAMMPS_NS {
namespace Luding {

  bool threads_available()
  {
#if defined(_OPENMP)
    // a weak function that did not resolve has address 0
    return &omp_get_thread_num != nullptr && &omp_get_num_threads != nullptr;
#else
    return false;
#endif
  }

  bool built_with_openmp()
  {
#if defined(_OPENMP)
    return true;
#else
    return false;
#endif
  }

  void parallel(int wanted, void (*body)(void *, int, int), void *context)
  {
#if defined(_OPENMP)
    if (wanted > 1 && threads_available()) {
#pragma omp parallel num_threads(wanted)
      body(context, omp_get_thread_num(), omp_get_num_threads());
      return;
    }
#endif
    (void) wanted;
    body(context, 0, 1);
  }

  void barrier()
  {
#if defined(_OPENMP)
    if (threads_available()) {
#pragma omp barrier
    }
#endif
  }

  void RowBuffers::reserve(int nthreads, int nrows, int w)
  {
    if (w != width) data.clear();
    width = w;
    const size_t size = (size_t) nrows * w;
    if ((int) data.size() < nthreads - 1) data.resize(nthreads - 1);
    // growing keeps the (zero) contents and fills the new rows with zero
    for (auto &buffer : data)
      if (buffer.size() < size) buffer.resize(size, 0.0);
  }

  void RowBuffers::add_into(double *target, int nthreads, int begin, int end,
                            const std::pair<int, int> *written)
  {
    for (int t = 1; t < nthreads; t++) {
      const int first = written ? std::max(begin, written[t].first) : begin;
      const int last = written ? std::min(end, written[t].second) : end;
      if (first >= last) continue;
      const size_t lo = (size_t) first * width, hi = (size_t) last * width;
      double *buffer = data[t - 1].data();
      for (size_t k = lo; k < hi; k++) {
        target[k] += buffer[k];
        buffer[k] = 0.0;
      }
    }
  }

}    // namespace Luding
}    // namespace LAMMPS_NS
