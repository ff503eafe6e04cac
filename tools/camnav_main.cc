// camnav: the command for offline jobs (check, floorplan, ...). See docs in README.md.
#include <exception>
#include <iostream>

#include "tools/commands.h"

int main(int argc, char** argv) {
  using namespace camnav::tools;
  CLI::App app{"camnav: indoor visual navigation, offline tools"};
  app.require_subcommand(1);
  CommandContext context;
  AddCheckCommand(app, context);
  AddFloorplanCommand(app, context);
  AddSimCommand(app, context);
  AddViewsCommand(app, context);
  AddRelposeCommand(app, context);
  AddLocateCommand(app, context);
  AddEvalCommand(app, context);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "camnav: " << e.what() << "\n"
              << "Run 'camnav --help' for usage.\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "camnav: internal error: " << e.what() << "\n";
    return kInternalError;
  }
  return context.exit_code;
}
