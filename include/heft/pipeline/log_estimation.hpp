#pragma once
/// @file
/// End to end: a log file in, an EstimationResult out (what `heft estimate` does). Streams the file
/// into an EstimationSession (estimation_session.hpp), once per pass: the static-log check (up to the
/// first moving row), the estimate, the estimate after a change. Where the automatic cutoff applies
/// to a sensor-frame log without the change detector, one pass reads the file for both the cutoff and
/// the estimate, keeping the samples in memory (16 doubles a row, up to 2^21 rows: 256 MiB); a longer
/// log, or a joint-space one, is read once for the spectrum (constant memory) and once more for the
/// estimate. Either way the estimate is the same to the last bit.

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "heft/estimation/estimation_result.hpp"
#include "heft/pipeline/estimation_options.hpp"
#include "heft/pipeline/estimation_session.hpp"

namespace heft {

/// Whether a whole log is static, and why.
struct StaticLogCheck {
  bool is_static = false;
  std::size_t rows = 0;          ///< rows read (the check stops at the first moving row)
  std::string reason;            ///< "every row still: |w| <= 0.05 rad/s ..." or the first moving row
};

/// Reads `samples` (a sensor-frame or joint-space log of `layout`) until a row moves: still means
/// |ω| (|q̇|) within limits.angular_velocity on every row; a joint-space log without q̇ compares
/// consecutive rows' q (StillLimits). A log with no row is not static.
StaticLogCheck DetectStaticLog(const StreamLayout& layout, const SampleSource& samples, const StillLimits& limits = {});

/// What LogEstimationOptions::auto_cutoff and auto_cutoff_by_default came to for one log.
struct ResolvedCutoff {
  LogEstimationOptions options;            ///< with cutoff_hz set where a cutoff was chosen, both flags cleared
  std::optional<AutoCutoffChoice> choice;  ///< the automatic cutoff, if one was chosen
  std::vector<std::string> warnings;       ///< for the result (no band; too short, estimated unfiltered)
  void AddTo(EstimationResult& result) const;  ///< choice and warnings into the result
};

/// Resolves the automatic cutoff before a pass over the whole log: reads `samples` once (the
/// wrench's spectrum, AutoCutoffFromLog's rule; the wrench kept in memory up to 2^21 rows, 96 MiB,
/// beyond that streamed) when auto_cutoff is set, or when
/// auto_cutoff_by_default is and the layout is a sensor-frame one with dw*, without detect_changes
/// or a cutoff in Hz; otherwise reads nothing. `source` names the log in messages. EstimateFromLog
/// does this for files; the Python binding for arrays. @throws std::runtime_error with auto_cutoff
/// for a log too short for a spectrum (auto_cutoff_by_default: a warning, and no filter, instead).
ResolvedCutoff ResolveCutoff(const LogEstimationOptions& options, const StreamLayout& layout,
                             const std::string& source, const SampleSource& samples);

/// Opens a log's samples from its start again (for a pass that only reads, such as the spectrum).
using SampleSourceFactory = std::function<SampleSource()>;
/// One pass of an EstimationSession over a whole log: estimates from the samples with t ≥ t_from,
/// runs the change detector if `detect`; `skip_before`: samples before t_from are not pushed at all
/// (a filtered pass then starts its filter at t_from), else they are pushed and not estimated from.
using EstimationPass =
    std::function<EstimationResult(const LogEstimationOptions& options, double t_from, bool detect, bool skip_before)>;

/// EstimateFromLog over any log that can be read more than once (a file; the Python binding's
/// arrays): the automatic cutoff (ResolveCutoff), the pass, and with detect_changes the pass that
/// estimates the payload after the last change — behind the automatic cutoff when one applies
/// (auto_cutoff, or auto_cutoff_by_default on a sensor-frame log with dw*), with the filter starting
/// at that change; unfiltered otherwise. @throws as EstimateFromLog.
EstimationResult EstimateWithPasses(const LogEstimationOptions& options, const StreamLayout& layout,
                                    const std::string& source, const SampleSourceFactory& open,
                                    const EstimationPass& pass);

/// `--cutoff auto`: reads the log's wrench (in memory up to 2^21 rows, then streamed), takes its power
/// spectrum (Welch, 8 s segments where the log allows three, shorter otherwise: spectrum.hpp) and sets the cutoff at the
/// highest frequency where any wrench channel stands 10 dB above its white-noise floor. Motion above
/// that band is buried in the wrench's noise and cannot inform the estimate; below it nothing is
/// cut. Because the same zero-phase filter runs over wrench and regressor, a cutoff inside the motion's
/// band would lose excitation but bias nothing (docs/accuracy.md, "The automatic cutoff"). The cutoff
/// is then kept within [the lowest whose filter edges lose ≤ 10 % of the rows, rate / 5].
/// @throws LogFormatError as EstimateFromLog; std::runtime_error for a log too short (< 32 rows).
AutoCutoffChoice AutoCutoffFromLog(const std::string& path, const LogEstimationOptions& options);

/// Runs the estimation. @throws LogFormatError for a file that cannot be read, is empty, lacks a
/// column, has joint columns that do not match the robot, or (strict) has a bad row;
/// std::runtime_error if no sample could be used; std::invalid_argument for bad options (also a
/// joint-space log without a robot).
EstimationResult EstimateFromLog(const std::string& path, const LogEstimationOptions& options);

}  // namespace heft
