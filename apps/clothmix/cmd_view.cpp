// clothmix view: the interactive mixing studio in the browser (docs/viewer.md). Loads the recipe,
// starts a local HTTP server (127.0.0.1 unless --host says otherwise) that serves the built page
// and the mixing API, prints its URL on stdout, and decomposes the motions in the background while
// the page shows progress. Ctrl-C stops it.
#include <cstdio>
#include <iostream>
#include <string>

#include "cli_support.hpp"
#include "clothmix/core/error.hpp"
#include "commands.hpp"

#ifdef CLOTHMIX_HAVE_SERVER
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <thread>

#include "clothmix/app/recipe.hpp"
#include "clothmix/server/server.hpp"
#include "clothmix/server/session.hpp"
#include "clothmix/server/static_files.hpp"

extern char** environ;
#endif

namespace clothmix::cli {

namespace {

struct ViewArgs {
  std::string recipe;
  int port = 0;
  std::string host = "127.0.0.1";
  bool open = false;
  std::string viewer_dir;
  std::string save_dir;
};

#ifdef CLOTHMIX_HAVE_SERVER
// Asks the desktop to open `url` (xdg-open); a failure only prints a note.
void open_browser(const std::string& url) {
  pid_t pid = 0;
  std::string program = "xdg-open";
  char* argv[] = {program.data(), const_cast<char*>(url.c_str()), nullptr};
  if (posix_spawnp(&pid, "xdg-open", nullptr, nullptr, argv, environ) != 0) {
    std::cerr << "clothmix view: could not start a browser (xdg-open); open " << url << "\n";
  }
}

void run_view(const ViewArgs& args, const GlobalOptions& global) {
  const app::Recipe recipe = app::load_recipe(args.recipe);
  const auto viewer_dir = server::find_viewer_dir(args.viewer_dir, server::default_viewer_dirs());
  if (!viewer_dir) {
    throw UsageError(args.viewer_dir.empty()
                         ? "the viewer page was not found (build with CLOTHMIX_BUILD_VIEWER, "
                           "install, or pass --viewer-dir DIR holding index.html)"
                         : "--viewer-dir '" + args.viewer_dir + "' holds no index.html");
  }
  ProgressPrinter printer(global);
  server::SessionOptions session_options;
  session_options.save_dir = args.save_dir;
  session_options.progress = printer.callback();
  server::Session session(recipe, session_options);

  server::ServerOptions options;
  options.host = args.host;
  options.port = args.port;
  options.viewer_dir = *viewer_dir;
  server::ViewServer http(session, options);

  // SIGINT / SIGTERM stop the server from a watcher thread (blocked everywhere else).
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  http.bind();
  std::cout << http.url() << std::endl;
  if (!global.quiet) {
    std::cerr << "clothmix view: serving " << args.recipe << " at " << http.url()
              << " (Ctrl-C stops)\n";
  }
  if (args.open) open_browser(http.url());
  session.start();

  std::thread watcher([&] {
    int received = 0;
    sigwait(&signals, &received);
    http.stop();
  });
  http.run();
  // run() only returns after stop(): the watcher has taken its signal.
  watcher.join();
  printer.finish();
}
#endif

}  // namespace

void register_view(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("view", "Start the interactive mixing studio in the browser");
  auto args = std::make_shared<ViewArgs>();
  cmd->add_option("recipe", args->recipe, "Mixing recipe (TOML) to open")->required();
  cmd->add_option("--port", args->port, "Port to listen on (default: any free port)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--host", args->host,
                  "Address to bind (default 127.0.0.1; others expose the studio on the network)");
  cmd->add_flag("--open", args->open, "Also open the page in the default browser");
  cmd->add_option("--viewer-dir", args->viewer_dir,
                  "Directory of the built page (default: the build tree, then the install)");
  cmd->add_option("--save-dir", args->save_dir,
                  "Where Save writes NAME.toml and NAME.pc2 (default: the recipe's directory)");
  cmd->callback([args, &global] {
    run_command("view", [&] {
#ifdef CLOTHMIX_HAVE_SERVER
      run_view(*args, global);
#else
      (void)global;
      throw UsageError("this clothmix was built without the viewer (configure with "
                       "-DCLOTHMIX_BUILD_VIEWER=ON and cpp-httplib installed)");
#endif
    });
  });
}

}  // namespace clothmix::cli
