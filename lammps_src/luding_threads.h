/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: threads for the /omp styles (pair gran/luding/omp, fix
   wall/gran/luding/omp), on the OpenMP runtime of the process.

   The plugin links no OpenMP runtime.  luding_threads.cpp alone is compiled
   with OpenMP; its calls into the runtime (GOMP_parallel, omp_get_thread_num,
   ...) are weak and resolve from the process that loads the plugin, which
   for a LAMMPS with the OPENMP package has one (the wheels' bundled libgomp,
   or the system's), the way the LAMMPS and MPI symbols resolve.  Without a
   runtime in the process, or in a build without OpenMP (LUDING_OPENMP=OFF,
   a compiler without it), every parallel call runs its body once, as
   thread 0 of 1.

   What the loops own: thread t works on a contiguous share of the rows
   (share()), writes the history and per-grain outputs of those rows only,
   and adds forces into its own buffer (RowBuffers); the buffers are summed
   into LAMMPS's arrays after a barrier, in thread order, so that the same
   thread count gives the same numbers every run.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_THREADS_H
#define LMP_LUDING_THREADS_H

#include <utility>
#include <vector>

namespace LAMMPS_NS {
namespace Luding {

  // whether parallel() can run more than one thread in this process, and
  // whether this build has OpenMP at all (if not, it never can)
  bool threads_available();
  bool built_with_openmp();

  // body(context, tid, nthreads) on up to `wanted` threads; nthreads is the
  // number the runtime gave (1 without a runtime)
  void parallel(int wanted, void (*body)(void *, int, int), void *context);

  // all threads of the enclosing parallel() wait here (nothing in serial)
  void barrier();

  // the same for a callable body(tid, nthreads), e.g. a lambda
  template <class F> void in_threads(int wanted, F &body)
  {
    parallel(
        wanted, [](void *f, int tid, int nthreads) { (*static_cast<F *>(f))(tid, nthreads); },
        &body);
  }

  // thread tid's contiguous share [begin, end) of n rows
  inline void share(int n, int tid, int nthreads, int &begin, int &end)
  {
    const int base = n / nthreads, extra = n % nthreads;
    begin = tid * base + (tid < extra ? tid : extra);
    end = begin + base + (tid < extra ? 1 : 0);
  }

  // Per-thread arrays of `width` doubles per row for threads 1..n-1 (thread 0
  // writes into LAMMPS's array itself).  They are all zero between uses:
  // add_into() clears each row as it sums it, so no step pays a separate
  // clearing pass.
  class RowBuffers {
   public:
    // room for rows [0, nrows) on threads 1..nthreads-1 (new rows are zero)
    void reserve(int nthreads, int nrows, int width);
    // thread tid's buffer (tid >= 1), row i at [width * i]
    double *of(int tid) { return data[tid - 1].data(); }
    // rows [begin, end): target += buffers of threads 1..nthreads-1 in
    // thread order; the buffers' rows are zeroed.  written[t], if given,
    // holds rows [first, last) outside of which thread t wrote nothing:
    // only those rows of its buffer are read
    void add_into(double *target, int nthreads, int begin, int end,
                  const std::pair<int, int> *written = nullptr);

   private:
    int width = 0;
    std::vector<std::vector<double>> data;
  };

}    // namespace Luding
}    // namespace LAMMPS_NS

#endif
