#include "commands.hpp"

int main(int argc, char** argv) { return helitrack::app::RunCli(argc, argv); }
