// clothmix: simulate cloth, decompose motion into independent components, mix motions.
#include <CLI/CLI.hpp>

#include "cli_support.hpp"
#include "clothmix/core/memory.hpp"
#include "clothmix/version.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace clothmix::cli;
  // A simulation's steps allocate and free the same large temporaries (clothmix/core/memory.hpp).
  clothmix::keep_freed_memory();
  CLI::App app{"clothmix — directable cloth: simulate, decompose (FastICA) and mix motions"};
  app.set_version_flag("--version", std::string("clothmix ") + clothmix::kVersion);
  app.require_subcommand(1);
  app.fallthrough();
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "No progress output");
  app.add_flag("-v,--verbose", global.verbose, "More detail on stderr");

  register_info(app, global);
  register_convert(app, global);
  register_simulate(app, global);
  register_ica(app, global);
  register_decompose(app, global);
  register_blend(app, global);
  register_generate(app, global);
  register_demo(app, global);
  register_view(app, global);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  } catch (const ExitRequest& e) {
    return e.code;
  }
  return kExitOk;
}
