// Issue 17: the lean executable's stand-ins (command_table.cpp) are the plug-in's commands, with
// their one-line help exactly as the commands register it, in the full set's order after the light
// commands; `teletune --help` and the "did you mean" suggestions are then the same as the full CLI's.
#include <gtest/gtest.h>

#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "command_table.hpp"
#include "commands.hpp"
#include "teletune/core/provenance.hpp"

namespace {
std::vector<CLI::App*> top_level(CLI::App& app) {
  return app.get_subcommands([](const CLI::App*) { return true; });
}
}  // namespace

TEST(CommandTable, StandInsAreThePluginCommandsWithTheirOwnHelp) {
  CLI::App full;
  teletune::cli::Registry reg_full;
  teletune::cli::register_commands(full, reg_full);  // commands_all.cpp: every command
  CLI::App light;
  teletune::cli::Registry reg_light;
  teletune::cli::register_network_commands(light, reg_light);  // what the lean executable runs itself
  teletune::cli::register_margin_commands(light, reg_light);

  const auto all = top_level(full);
  const auto lean = top_level(light);
  const auto table = teletune::cli::plugin_commands();
  ASSERT_EQ(all.size(), lean.size() + table.size());
  for (std::size_t i = 0; i < lean.size(); ++i) {
    EXPECT_EQ(all[i]->get_name(), lean[i]->get_name());
    EXPECT_FALSE(teletune::cli::is_plugin_command(lean[i]->get_name())) << lean[i]->get_name();
  }
  for (std::size_t i = 0; i < table.size(); ++i) {
    const CLI::App* c = all[lean.size() + i];
    EXPECT_EQ(c->get_name(), std::string(table[i].name));
    EXPECT_EQ(c->get_description(), std::string(table[i].description)) << c->get_name();
    EXPECT_TRUE(teletune::cli::is_plugin_command(c->get_name()));
  }
}

TEST(CommandTable, CommandWordIsTheFirstNonOption) {
  std::string a0 = "teletune", v = "--version", h = "-h", t = "tune", x = "--kp";
  std::vector<char*> argv{a0.data(), v.data(), t.data(), x.data()};
  EXPECT_EQ(teletune::cli::command_word(static_cast<int>(argv.size()), argv.data()), "tune");
  std::vector<char*> none{a0.data(), h.data()};
  EXPECT_EQ(teletune::cli::command_word(static_cast<int>(none.size()), none.data()), "");
  EXPECT_FALSE(teletune::cli::is_plugin_command(""));
  EXPECT_FALSE(teletune::cli::is_plugin_command("stability"));
}

TEST(CommandTable, VersionIsTheProvenanceVersionLine) {
  // The driver prints the version from version.hpp (the lean executable links no OpenSSL, whose
  // provenance.cpp holds version_line()): the same text.
  std::ostringstream out;
  std::streambuf* saved = std::cout.rdbuf(out.rdbuf());
  const int rc = teletune::cli::run_cli(std::vector<std::string>{"teletune", "--version"});
  std::cout.rdbuf(saved);
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(out.str(), teletune::version_line() + "\n");
}
