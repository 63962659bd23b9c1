// procamsim's command line with one more touch detector registered.
#include "band_detector.h"
#include "eval/cli.h"

int main(int argc, char** argv) {
  RegisterBandDetector();
  return procamsim::RunCli(argc, argv);
}
