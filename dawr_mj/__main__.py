from dawr_mj.runners.cli import entry

entry()
