add_library(procamsim_eval INTERFACE)
