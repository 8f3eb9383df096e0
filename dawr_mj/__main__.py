import sys

from dawr_mj.runners.cli import main

sys.exit(main())
