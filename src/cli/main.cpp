#include <iostream>

#include "jamode/cli/cli.hpp"

int main(int argc, char** argv) { return jamode::run_cli(argc, argv, std::cout, std::cerr); }
