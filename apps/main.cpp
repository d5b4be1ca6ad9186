#include "cli.hpp"

int main(int argc, char** argv) { return imfphd::cli::run(argc, argv); }
