// camnav: the command for offline jobs (check, floorplan, ...). See docs in README.md.
#include <exception>
#include <iostream>

#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "media/camera_source.h"
#include "tools/commands.h"

namespace camnav::tools {

int ReportFailure(const char* command, bool as_json, int exit_code, const std::string& error_code,
                  const std::string& message) {
  if (as_json) {
    std::cout << nlohmann::json{{"ok", false},
                                {"error", {{"code", error_code}, {"message", message}}}}
                     .dump()
              << "\n";
  } else {
    std::cerr << "camnav " << command << ": " << error_code << ": " << message << "\n";
  }
  return exit_code;
}

}  // namespace camnav::tools

int main(int argc, char** argv) {
  using namespace camnav::tools;
  // OpenCV's own warnings (e.g. the end of an image sequence) are not the command's messages.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  camnav::media::SetStreamDefaults();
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
  AddVocabularyCommand(app, context);
  AddRouteCommand(app, context);
  AddReplayCommand(app, context);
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
