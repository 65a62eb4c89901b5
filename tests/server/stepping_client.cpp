// A client process for the server tests' "client killed mid-call": connects, creates a shared
// world, prints its id, then makes one long Step call, in which the test kills it.
#include <iostream>

#include "klimt/client.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: stepping_client ADDRESS MODEL\n";
    return 2;
  }
  klimt::Client client(argv[1]);
  const klimt::RemoteModel model = client.load_model(argv[2]);
  klimt::WorldSettings settings;
  settings.shared = true;
  const klimt::RemoteWorld world = client.create_world(model, settings);
  std::cout << world.id << std::endl;
  client.step(world, 5'000'000, Eigen::VectorXd::Zero(model.nv));
  return 0;
}
