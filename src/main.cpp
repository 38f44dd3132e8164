#include <CLI/CLI.hpp>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"boostdesign: certified switching controllers for DC-DC boost converters"};
  app.set_version_flag("--version", std::string("boostdesign ") + BOOSTDESIGN_VERSION);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
