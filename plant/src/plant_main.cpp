// hil-plant: the simulated ARROW or SPIDER4 machine on DDS (see plant_node.hpp for what a run is).

#include "plant_node.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  CLI::App app{"hil-plant: the simulated machine (true dynamics, friction, encoders, limits, safe stop) on DDS"};
  hil::plant::PlantOptions plant_options;
  hil::dds::NodeOptions node_options;
  hil::plant::add_plant_options(app, plant_options);
  hil::dds::add_node_options(app, node_options, "plant");
  CLI11_PARSE(app, argc, argv);

  hil::dds::setup_logging(node_options);
  hil::dds::install_stop_handlers();
  try {
    hil::plant::PlantNode node(plant_options, node_options);
    return node.run();
  } catch (const std::invalid_argument& e) {
    spdlog::error("{}", e.what());
    return hil::dds::exit_bad_input;
  } catch (const std::exception& e) {
    spdlog::error("hil-plant: {}", e.what());
    return hil::dds::exit_failed;
  }
}
