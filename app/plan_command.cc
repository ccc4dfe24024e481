// endoguide plan: the TBNA protocol of a scenario (Section 3.2): protocol.json,
// scans.csv, protocol.pdf and views/*.png in --out.
#include <unistd.h>

#include <ctime>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>

#include "app/commands.h"
#include "model/base/error.h"
#include "planning/protocol.h"
#include "planning/protocol_output.h"
#include "render/progress.h"

namespace endoguide::app {

// Wall time since the process started, ms (/proc/self/stat's start time, in
// clock ticks since boot, against CLOCK_BOOTTIME); -1 if unknown.
double msSinceProcessStart() {
  std::ifstream in("/proc/self/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t close = stat.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return -1;
  std::istringstream fields(stat.substr(close + 2));
  std::string field;
  for (int i = 3; i < 22 && fields >> field; ++i) {
  }
  unsigned long long startTicks = 0;
  if (!(fields >> startTicks)) return -1;
  timespec now{};
  if (clock_gettime(CLOCK_BOOTTIME, &now) != 0) return -1;
  const double nowMs = now.tv_sec * 1e3 + now.tv_nsec / 1e6;
  return nowMs - 1e3 * double(startTicks) / double(sysconf(_SC_CLK_TCK));
}

// Plans, writes and reports; shared with `demo`. The process draws nothing
// else, so the pictures go to the render worker.
std::vector<std::filesystem::path> runPlan(const std::string& scenario, const std::string& out,
                                           const PlanOptions& options) {
  std::unique_ptr<ProgressBar> bar;
  std::string stageName;
  PlanOptions withWorker = options;
  withWorker.renderWorker = true;
  const double startupMs = msSinceProcessStart();
  std::vector<Protocol> plans =
      planProtocols(scenario, withWorker, [&](int i, int n, const std::string& what) {
        if (!bar) bar = std::make_unique<ProgressBar>("plan", n);
        bar->update(i);
        stageName = what;
      });
  if (bar) bar->finish();
  // From exec to the plan: the dynamic loader and the libraries' initializers (10 ms ticks).
  if (startupMs >= 0)
    plans.front().timingsMs.insert(plans.front().timingsMs.begin(), {"startup", startupMs});
  const auto written = writeProtocolOutputs(plans, out);
  std::cout << protocolSummaryText(plans);
  return written;
}

namespace {

// A record printed on the sheet: valid UTF-8, no control characters, at most
// 200 bytes; InputError naming the option otherwise.
std::string sheetRecord(const std::string& option, const std::string& value) {
  if (value.size() > 200)
    throw InputError(option + ": " + std::to_string(value.size()) + " bytes (limit 200)");
  for (std::size_t i = 0; i < value.size();) {
    const unsigned char c = value[i];
    const int n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    bool ok = n > 0 && i + n <= value.size() && (n == 1 ? c >= 0x20 && c != 0x7f : c >= 0xc2);
    for (int k = 1; ok && k < n; ++k) ok = (static_cast<unsigned char>(value[i + k]) >> 6) == 2;
    if (!ok)
      throw InputError(option + ": not printable UTF-8 text (byte " + std::to_string(i) + ")");
    i += n;
  }
  return value;
}

}  // namespace

Action addPlanCommand(CLI::App& cli) {
  struct Options {
    std::string scenario, out;
    std::optional<int> k;
    std::optional<double> coverage;
    std::string patient, author;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sub = cli.add_subcommand(
      "plan", "Plan a TBNA protocol: needles, probabilities, instructions, PDF sheet");
  sub->add_option("scenario", o->scenario,
                  "SCENARIO.json (anatomy, endoscope, target, biopsy_site, needles)")
      ->required();
  sub->add_option("--out", o->out,
                  "output directory: protocol.json, scans.csv, protocol.pdf, views/")
      ->required();
  sub->add_option("--k", o->k, "most needles on the protocol (overrides needles.k; default 5)");
  sub->add_option("--coverage", o->coverage,
                  "stop once the cumulative probability reaches this, in (0, 1] (default 0.99)");
  sub->add_option("--patient", o->patient,
                  "patient / study identifier printed on the sheet (else a blank to fill in)");
  sub->add_option("--author", o->author, "who made the plan, printed on the sheet");
  return [o] {
    PlanOptions options;
    options.k = o->k;
    options.coverage = o->coverage;
    options.patient = sheetRecord("--patient", o->patient);
    options.author = sheetRecord("--author", o->author);
    for (const auto& path : runPlan(o->scenario, o->out, options))
      std::cout << "wrote " << path.string() << "\n";
  };
}

}  // namespace endoguide::app
