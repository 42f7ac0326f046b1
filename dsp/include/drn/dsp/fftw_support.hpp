#pragma once
// FFTW thread safety: planning (fftwf_plan_*, fftwf_destroy_plan, wisdom import/export) is not
// thread-safe in FFTW; executing a plan with fftwf_execute_dft on per-instance buffers is. Every drn
// component that creates or destroys fftwf plans holds this mutex while doing so.
#include <mutex>
#include <string>

namespace drn {

/// The one process-wide mutex guarding FFTW's planner.
std::mutex& fftw_planner_mutex();

/// How much time FFTW spends choosing an algorithm when a plan is made (once per configuration).
enum class FftPlanRigor {
  kEstimate,  ///< heuristic, instant (tests)
  kMeasure,   ///< times candidate algorithms (default for processing; seconds once, faster runs)
};

/// Import wisdom from `path` if the file exists (silently ignored when it does not or is invalid);
/// caller must hold fftw_planner_mutex(). Returns true if wisdom was imported.
bool fftw_import_wisdom_locked(const std::string& path);
/// Export the accumulated wisdom to `path` (best effort); caller must hold fftw_planner_mutex().
void fftw_export_wisdom_locked(const std::string& path);

}  // namespace drn
