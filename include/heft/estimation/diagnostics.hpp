#pragma once
/// @file
/// What heft says about a log beyond the estimate: each finding a `Diagnostic` with a stable code,
/// a severity, the channels it concerns, a message and the remedy (an option or an action).
/// Every result carries the list (`EstimationResult::diagnostics`, the result JSON's `diagnostics`,
/// each `heft live` line, the Python result); it is empty when all is well. docs/diagnostics.md
/// lists every code, when it fires, and the test that shows it fires and the one that shows it
/// does not.

#include <string>
#include <string_view>
#include <vector>

namespace heft {

enum class DiagnosticSeverity {
  kInfo,     ///< worth knowing; the estimate stands
  kWarning,  ///< the estimate may be wrong in the way the message says
  kError,    ///< the estimate is wrong or undetermined for the reason given
};

constexpr std::string_view ToString(DiagnosticSeverity s) noexcept {
  switch (s) {
    case DiagnosticSeverity::kInfo: return "info";
    case DiagnosticSeverity::kWarning: return "warning";
    case DiagnosticSeverity::kError: return "error";
  }
  return "error";
}

/// One finding. `code` is one of the kDiagnostic* names below (stable: scripts match on it);
/// `channels` names wrench channels ("fx" .. "tz"), quantities ("mass", "com", "inertia") or
/// columns, whichever the code concerns (empty when none applies); `remedy` names the option or
/// action that fixes it (never empty for warnings and errors).
struct Diagnostic {
  std::string code;
  DiagnosticSeverity severity = DiagnosticSeverity::kWarning;
  std::vector<std::string> channels;
  std::string message;
  std::string remedy;
};

// The codes. Each names what was found, not what to do.
inline constexpr std::string_view kDiagnosticWrenchSign = "wrench_sign";        ///< data fit the opposite sign
inline constexpr std::string_view kDiagnosticOffsetMissing = "offset_missing";  ///< offsets would remove residuals
inline constexpr std::string_view kDiagnosticOffsetDrift = "offset_drift";      ///< a channel's residual trends
inline constexpr std::string_view kDiagnosticModelMisfit = "model_misfit";      ///< residual far above the noise
inline constexpr std::string_view kDiagnosticNotExcited = "not_excited";        ///< the motion cannot bound it
inline constexpr std::string_view kDiagnosticStuck = "stuck";                   ///< a channel does not change
inline constexpr std::string_view kDiagnosticSaturation = "saturation";        ///< a channel at its range
inline constexpr std::string_view kDiagnosticTime = "time";                     ///< leaps, repeats, wild stamps
inline constexpr std::string_view kDiagnosticProjectionLarge = "projection_large";  ///< consistency moved far
inline constexpr std::string_view kDiagnosticBoundsExcludeCom = "bounds_exclude_com";  ///< --bounds vs the data's COM
inline constexpr std::string_view kDiagnosticSwinging = "swinging";  ///< a resonance the rigid fit cannot follow
inline constexpr std::string_view kDiagnosticHalvesDisagree = "halves_disagree";  ///< the log's halves give different payloads

/// The highest severity among `diagnostics` at or above `at_least`, i.e. whether `--fail-on` fires.
inline bool AnyAtLeast(const std::vector<Diagnostic>& diagnostics, DiagnosticSeverity at_least) noexcept {
  for (const Diagnostic& d : diagnostics) {
    if (static_cast<int>(d.severity) >= static_cast<int>(at_least)) return true;
  }
  return false;
}

}  // namespace heft
