#include "cli_support.hpp"

#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <exception>

#include "clothmix/core/error.hpp"

namespace clothmix::cli {

ProgressPrinter::ProgressPrinter(const GlobalOptions& global)
    : quiet_(global.quiet), tty_(isatty(fileno(stderr)) != 0) {}

ProgressPrinter::~ProgressPrinter() { finish(); }

ProgressCallback ProgressPrinter::callback() {
  return [this](const ProgressEvent& e) {
    print(e);
    return true;
  };
}

void ProgressPrinter::finish() {
  if (open_line_) {
    std::fputc('\n', stderr);
    open_line_ = false;
  }
}

void ProgressPrinter::print(const ProgressEvent& e) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const bool new_stage = e.stage != last_stage_;
  if (tty_) {
    if (!new_stage && now - last_print_ < std::chrono::milliseconds(50) && e.fraction < 1.0) return;
    if (new_stage) finish();
    const int width = 30;
    const int filled = static_cast<int>(e.fraction * width + 0.5);
    std::string bar(static_cast<std::size_t>(std::clamp(filled, 0, width)), '#');
    bar.resize(width, '.');
    fmt::print(stderr, "\r{:<10} [{}] {:3.0f}%  {}\x1b[K", e.stage, bar, 100.0 * e.fraction,
               e.detail);
    open_line_ = true;
  } else {
    if (!new_stage && now - last_print_ < std::chrono::seconds(2) && e.fraction < 1.0) return;
    fmt::print(stderr, "{}: {:3.0f}% {}\n", e.stage, 100.0 * e.fraction, e.detail);
  }
  std::fflush(stderr);
  last_stage_ = e.stage;
  last_print_ = now;
}

int run_guarded(const std::string& command, const std::function<void()>& body) {
  try {
    body();
    return kExitOk;
  } catch (const InputError& e) {
    fmt::print(stderr, "clothmix {}: error: {}\n", command, e.what());
    return kExitInput;
  } catch (const IoError& e) {
    fmt::print(stderr, "clothmix {}: error: {}\n", command, e.what());
    return kExitIo;
  } catch (const UsageError& e) {
    fmt::print(stderr, "clothmix {}: error: {}\n", command, e.what());
    return kExitUsage;
  } catch (const SimulationDiverged& e) {
    fmt::print(stderr, "clothmix {}: error: {}\n", command, e.what());
    return kExitDiverged;
  } catch (const Cancelled&) {
    fmt::print(stderr, "clothmix {}: cancelled\n", command);
    return kExitCancelled;
  } catch (const std::exception& e) {
    fmt::print(stderr, "clothmix {}: internal error: {}\n", command, e.what());
    return kExitFailure;
  }
}

void run_command(const std::string& command, const std::function<void()>& body) {
  const int code = run_guarded(command, body);
  if (code != kExitOk) throw ExitRequest{code};
}

}  // namespace clothmix::cli
