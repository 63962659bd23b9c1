#include "eval/cli.h"

int main(int argc, char** argv) { return procamsim::RunCli(argc, argv); }
